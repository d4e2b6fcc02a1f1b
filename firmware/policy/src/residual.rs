//! A residual actor's base: the serpenoid its torques are added to (Johannink et al., "Residual
//! reinforcement learning for robot control", ICRA 2019).
//!
//! The base tracks `θ_j = A sin(φ_j) + offset` with a PD at the policy's rate, `φ_j` being joint
//! `j`'s phase of the modular observation's clock ([`Context::clock`]): the wave the clocked actor
//! reads is the one its base crawls with, so the actor knows where in the base's cycle each joint
//! is. The offset is the steering's (the brain's line-of-sight steerer), so the base holds the
//! commanded line by itself and the actor learns what a fixed gait cannot do: crawl with the joints
//! a fault took away, and faster.
//!
//! The brain sends `base + actor` as the torque command, behind the joint's own limiter; the
//! environment applies the same sum, computed by [`Base::torque`] from the same readings.

use core::f32::consts::TAU;

use serde::{Deserialize, Serialize};

use crate::CONTROL_HZ;
use crate::modular::{CLOCK_TICKS, Context};

/// The serpenoid and PD a residual actor's torques are added to.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Base {
    /// The wave's amplitude, deg.
    pub amplitude_deg: f32,
    /// Proportional gain, N m/rad.
    pub kp: f32,
    /// Derivative gain, N m s/rad.
    pub kd: f32,
}

/// A base a blob may not carry: not finite, an amplitude outside 0 to [`Base::MAX_AMPLITUDE_DEG`]
/// or a gain outside 0 to [`Base::MAX_GAIN`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BadBase;

impl Base {
    /// The serpenoid of the SIL's steered gait (30 deg), at the clock's 0.5 Hz and 43.2 deg, with
    /// the gait PD of host-sim (`Pd::GAIT`). Its peak speed (94 deg/s) is beyond the joints' 65
    /// deg/s limit, which their speed governor holds (docs/reconfiguration.md, Residual actors).
    pub const SERPENOID: Self = Self { amplitude_deg: 30.0, kp: 40.0, kd: 1.0 };
    /// The largest amplitude a base may have, deg: the joint range.
    pub const MAX_AMPLITUDE_DEG: f32 = 90.0;
    /// The largest gain a base may have: far above any the joints could follow at 50 Hz.
    pub const MAX_GAIN: f32 = 1000.0;

    /// Whether the base is one a blob may carry.
    pub fn validate(&self) -> Result<(), BadBase> {
        let within = |v: f32, max: f32| v.is_finite() && (0.0..=max).contains(&v);
        let ok = within(self.amplitude_deg, Self::MAX_AMPLITUDE_DEG)
            && within(self.kp, Self::MAX_GAIN)
            && within(self.kd, Self::MAX_GAIN);
        if ok { Ok(()) } else { Err(BadBase) }
    }

    /// Joint `j`'s reference angle and speed (rad, rad/s) at `context`'s tick, with `offset` (rad)
    /// added to the angle.
    pub fn reference(&self, j: usize, context: Context, offset: f32) -> (f32, f32) {
        let [sin, cos] = context.clock(j).map(|v| f32::from(v) / 32767.0);
        let amplitude = self.amplitude_deg.to_radians();
        let omega = TAU * CONTROL_HZ as f32 / CLOCK_TICKS as f32;
        (amplitude * sin + offset, amplitude * omega * cos)
    }

    /// The base's torque on joint `j` (N m), at its measured `angle` and `speed` (rad, rad/s).
    pub fn torque(&self, j: usize, context: Context, offset: f32, angle: f32, speed: f32) -> f32 {
        let (target, target_speed) = self.reference(j, context, offset);
        self.kp * (target - angle) + self.kd * (target_speed - speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(tick: u32) -> Context {
        Context { tick, ..Context::NONE }
    }

    #[test]
    fn the_reference_is_the_clocks_wave_and_its_derivative() {
        let b = Base::SERPENOID;
        let dt = 1.0 / CONTROL_HZ as f32;
        for j in 0..8 {
            for tick in 0..CLOCK_TICKS {
                let (a0, v0) = b.reference(j, at(tick), 0.0);
                let (a1, _) = b.reference(j, at(tick + 1), 0.0);
                assert!(a0.abs() <= 30f32.to_radians() + 1e-6);
                // A central-ish difference over one tick: the table's step is 3.6 deg of phase.
                let (am, _) = b.reference(j, at(tick + CLOCK_TICKS - 1), 0.0);
                let slope = (a1 - am) / (2.0 * dt);
                assert!((slope - v0).abs() < 0.01 * 30f32.to_radians() * TAU * 0.5 + 1e-3, "{slope} {v0}");
            }
        }
    }

    #[test]
    fn the_wave_travels_from_head_to_tail() {
        let b = Base::SERPENOID;
        // Joint 1 reaches at tick + 12 where joint 0 was at tick.
        for tick in 0..CLOCK_TICKS {
            let (a0, _) = b.reference(0, at(tick), 0.0);
            let (a1, _) = b.reference(1, at(tick + 12), 0.0);
            assert!((a0 - a1).abs() < 1e-6);
        }
    }

    #[test]
    fn the_pd_pulls_towards_the_offset_reference() {
        let b = Base::SERPENOID;
        let (target, speed) = b.reference(3, at(17), 0.1);
        assert!(b.torque(3, at(17), 0.1, target, speed).abs() < 1e-6);
        assert!(b.torque(3, at(17), 0.1, target - 0.1, speed) > 0.0);
        assert!((b.torque(3, at(17), 0.1, target, speed + 1.0) + b.kd).abs() < 1e-5);
    }

    #[test]
    fn a_base_out_of_range_is_refused() {
        assert_eq!(Base::SERPENOID.validate(), Ok(()));
        for bad in [
            Base { amplitude_deg: f32::NAN, ..Base::SERPENOID },
            Base { amplitude_deg: -1.0, ..Base::SERPENOID },
            Base { amplitude_deg: 91.0, ..Base::SERPENOID },
            Base { kp: f32::INFINITY, ..Base::SERPENOID },
            Base { kd: -0.5, ..Base::SERPENOID },
        ] {
            assert_eq!(bad.validate(), Err(BadBase), "{bad:?}");
        }
    }
}
