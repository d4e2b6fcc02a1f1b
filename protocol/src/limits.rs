//! The joint limits of thesis table 3.1, defined once. The joint firmware's defaults
//! (`snake_joint::JointConfig`), the simulated robot's (`snake_sim::RobotSpec`) and the policy's
//! observation normalisers and action scale (`snake_policy::Signal`) all read [`THESIS`], so a
//! robot with another torque limit rescales its policy's inputs and outputs with it: a policy is
//! trained for, and its blob format names, one set of these.

use crate::units::{NewtonMeter, Rad, RadPerSec, Unit};

/// A joint's range, speed and torque limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Range end: ± this many degrees from straight.
    pub range_deg: f32,
    /// Largest speed, deg/s.
    pub speed_deg_s: f32,
    /// Largest motor torque, N m.
    pub torque: f32,
}

/// Thesis table 3.1: ±42.5 deg, 65 deg/s, 6.5 N m.
pub const THESIS: JointLimits = JointLimits { range_deg: 42.5, speed_deg_s: 65.0, torque: 6.5 };

const DEG: f32 = core::f32::consts::PI / 180.0;

/// The smallest whole number of counts at or above `x` (`x` positive and within i16): a limit in
/// robot-bus counts that the limit itself never exceeds.
const fn ceil_counts(x: f32) -> i16 {
    let c = x as i16;
    if (c as f32) < x { c + 1 } else { c }
}

impl JointLimits {
    /// Range end, rad.
    pub const fn range(&self) -> f32 {
        self.range_deg * DEG
    }

    /// Largest speed, rad/s.
    pub const fn speed(&self) -> f32 {
        self.speed_deg_s * DEG
    }

    /// The range end in 16-bit robot-bus counts, rounded up.
    pub const fn range_counts(&self) -> i16 {
        ceil_counts(self.range() * Rad::PER_UNIT_16)
    }

    /// The speed limit in 16-bit robot-bus counts, rounded up.
    pub const fn speed_counts(&self) -> i16 {
        ceil_counts(self.speed() * RadPerSec::PER_UNIT_16)
    }

    /// The torque limit in 16-bit robot-bus counts, rounded up.
    pub const fn torque_counts(&self) -> i16 {
        ceil_counts(self.torque * NewtonMeter::PER_UNIT_16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_limits_in_counts_are_the_policy_s_normalisers() {
        // The values every shipped policy was trained with.
        assert_eq!(
            (THESIS.range_counts(), THESIS.speed_counts(), THESIS.torque_counts()),
            (7418, 1135, 6500)
        );
        assert!((THESIS.range() - 0.741_765).abs() < 1e-6);
        assert!((THESIS.speed() - 1.134_464).abs() < 1e-6);
    }
}
