//! Actions to torques: an action in [-1, 1] is a fraction of the yaw torque limit (thesis 4.5,
//! table 3.1: 6.5 N m).

use fixed::types::I17F15;
use snake_protocol::units::Torque;

use crate::Q15;
use crate::obs::Signal;

/// The torque of action 1.0; the same limit normalises the previous-torque observation.
pub const TORQUE_LIMIT: Torque = Torque::from_raw(Signal::PreviousTorque.limit_counts());

/// The torque command of a Q15 action, rounded half away from zero.
pub fn torque(action: Q15) -> Torque {
    // |action| <= 1, so the product is within ±6500 counts and its bits within an i32.
    let counts = I17F15::from(action).saturating_mul_int(i32::from(TORQUE_LIMIT.raw())).round();
    Torque::from_raw(counts.saturating_to_num())
}

/// The torque command of a float action in N m, for the trainer.
pub fn torque_si(action: f32) -> f32 {
    action.clamp(-1.0, 1.0) * TORQUE_LIMIT.to_si()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn full_scale_is_the_limit() {
        assert_eq!(torque(Q15::MAX).raw(), 6500);
        assert_eq!(torque(-Q15::MAX).raw(), -6500);
        assert_eq!(torque(Q15::ZERO).raw(), 0);
        assert_eq!(torque_si(2.0), 6.5);
    }

    /// Every action gives the torque of the integer rounding the goldens were made with.
    #[test]
    fn every_action_rounds_half_away_from_zero() {
        for a in i16::MIN..=i16::MAX {
            let num = i32::from(a) * 6500;
            let half = if num < 0 { -(1 << 14) } else { 1 << 14 };
            assert_eq!(i32::from(torque(Q15::from_bits(a)).raw()), (num + half) / (1 << 15), "{a}");
        }
    }

    proptest! {
        #[test]
        fn fixed_agrees_with_float(a in -i16::MAX..=i16::MAX) {
            let float = torque_si(f32::from(a) / 32768.0);
            prop_assert!((torque(Q15::from_bits(a)).to_si() - float).abs() <= 0.0005 + 1e-6);
        }
    }
}
