//! Actions to torques: an action in [-1, 1] is a fraction of the yaw torque limit (thesis 4.5,
//! table 3.1: 6.5 N m).

use snake_protocol::units::Torque;

use crate::obs::Signal;

/// The torque of action 1.0; the same limit normalises the previous-torque observation.
pub const TORQUE_LIMIT: Torque = Torque::from_raw(Signal::PreviousTorque.limit_counts());

/// The torque command of a Q15 action, rounded half away from zero.
pub fn torque(action: i16) -> Torque {
    let num = i32::from(action) * i32::from(TORQUE_LIMIT.raw());
    let half = if num < 0 { -(1 << 14) } else { 1 << 14 };
    // |num| <= 2^15 * 6500, so the quotient fits an i16 with room to spare.
    Torque::from_raw(((num + half) / (1 << 15)) as i16)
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
        assert_eq!(torque(i16::MAX).raw(), 6500);
        assert_eq!(torque(-i16::MAX).raw(), -6500);
        assert_eq!(torque(0).raw(), 0);
        assert_eq!(torque_si(2.0), 6.5);
    }

    proptest! {
        #[test]
        fn fixed_agrees_with_float(a in -i16::MAX..=i16::MAX) {
            let float = torque_si(f32::from(a) / 32768.0);
            prop_assert!((torque(a).to_si() - float).abs() <= 0.0005 + 1e-6);
        }
    }
}
