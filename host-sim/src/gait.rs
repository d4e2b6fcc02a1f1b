//! The built-in open-loop serpenoid gait (`snake_protocol::gait`, the one the brain runs), and a
//! joint-level PD that follows it, so the simulator moves and can be benchmarked before any
//! firmware runs against it.

use serde::{Deserialize, Serialize};
use snake_protocol::Axis;
pub use snake_protocol::gait::{GaitError, Serpenoid};

/// A joint PD at the physics rate: the simulator's own stand-in for the firmware's cascade, on
/// the gait axis (tracking) and on the other axis (holding straight).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pd {
    /// Proportional gain, N m/rad.
    pub kp: f32,
    /// Derivative gain, N m s/rad.
    pub kd: f32,
}

impl Pd {
    /// Gains that track the default gait within about a degree, and hold a joint straight as the
    /// planner's Position mode would.
    pub const GAIT: Pd = Pd { kp: 40.0, kd: 1.0 };

    /// The torque towards `target` (rad) at `target_speed` (rad/s) from `angle` and `speed`.
    pub fn torque(&self, target: f32, target_speed: f32, angle: f32, speed: f32) -> f32 {
        self.kp * (target - angle) + self.kd * (target_speed - speed)
    }
}

/// A PD on each joint: the gait axis (yaw, or pitch for a robot on its side) follows the gait, the
/// other holds zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitDriver {
    /// The gait.
    pub gait: Serpenoid,
    /// The axis that follows it.
    pub axis: Axis,
    /// The joints' PD.
    pub pd: Pd,
}

impl GaitDriver {
    /// The driver with [`Pd::GAIT`].
    pub fn new(gait: Serpenoid) -> Self {
        Self { gait, axis: Axis::Yaw, pd: Pd::GAIT }
    }

    /// Torques for every joint given their `(angles, speeds)` at time `t`.
    pub fn torques(&self, t: f64, states: &[([f32; 2], [f32; 2])]) -> Vec<[f32; 2]> {
        states
            .iter()
            .enumerate()
            .map(|(j, (angle, speed))| {
                let (target, target_speed) = self.gait.reference(j, t as f32);
                let mut torques = [0.0; 2];
                for (a, (torque, (angle, speed))) in
                    torques.iter_mut().zip(angle.iter().zip(speed)).enumerate()
                {
                    let (target, target_speed) =
                        if a == self.axis.index() { (target, target_speed) } else { (0.0, 0.0) };
                    *torque = self.pd.torque(target, target_speed, *angle, *speed);
                }
                torques
            })
            .collect()
    }
}
