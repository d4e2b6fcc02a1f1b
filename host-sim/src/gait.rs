//! The built-in open-loop serpenoid gait, and a joint-level PD that follows it, so the simulator
//! moves and can be benchmarked before any firmware runs against it.
//!
//! Joint `j` (0 = behind the head) follows `θ_j(t) = A sin(2π f t - j β) + γ`: a wave that travels
//! from head to tail, which pushes the body forward on anisotropic friction. `γ` turns.

use serde::{Deserialize, Serialize};
use snake_protocol::Axis;

/// Serpenoid gait parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Serpenoid {
    /// Amplitude A, deg.
    pub amplitude_deg: f32,
    /// Frequency f, Hz.
    pub frequency_hz: f32,
    /// Phase lag β between consecutive joints, deg.
    pub phase_lag_deg: f32,
    /// Offset γ, deg (non-zero turns).
    pub offset_deg: f32,
}

impl Default for Serpenoid {
    fn default() -> Self {
        Self { amplitude_deg: 30.0, frequency_hz: 0.33, phase_lag_deg: 60.0, offset_deg: 0.0 }
    }
}

impl Serpenoid {
    /// Checks the gait against the joint's range and speed limit (deg, deg/s).
    pub fn validate(&self, range_deg: f32, speed_limit_deg_s: f32) -> Result<(), String> {
        let finite = [self.amplitude_deg, self.frequency_hz, self.phase_lag_deg, self.offset_deg]
            .iter()
            .all(|v| v.is_finite());
        if !finite || self.amplitude_deg < 0.0 || self.frequency_hz < 0.0 {
            return Err(format!("gait parameters must be finite, amplitude and frequency >= 0: {self:?}"));
        }
        if self.amplitude_deg + self.offset_deg.abs() > range_deg {
            return Err(format!(
                "amplitude {} + |offset| {} deg exceeds the {range_deg} deg joint range",
                self.amplitude_deg, self.offset_deg
            ));
        }
        let peak = self.peak_speed_deg_s();
        if peak > speed_limit_deg_s {
            return Err(format!(
                "peak joint speed 2π f A = {peak:.1} deg/s exceeds the {speed_limit_deg_s} deg/s limit; lower the amplitude or frequency"
            ));
        }
        Ok(())
    }

    /// Peak joint speed, deg/s.
    pub fn peak_speed_deg_s(&self) -> f32 {
        std::f32::consts::TAU * self.frequency_hz * self.amplitude_deg
    }

    /// Angle and speed of joint `j` at time `t`, rad and rad/s.
    pub fn reference(&self, j: usize, t: f64) -> (f32, f32) {
        let omega = std::f64::consts::TAU * f64::from(self.frequency_hz);
        let phase = omega * t - j as f64 * f64::from(self.phase_lag_deg).to_radians();
        let a = f64::from(self.amplitude_deg).to_radians();
        let angle = a * phase.sin() + f64::from(self.offset_deg).to_radians();
        (angle as f32, (a * omega * phase.cos()) as f32)
    }
}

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
                let (target, target_speed) = self.gait.reference(j, t);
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
