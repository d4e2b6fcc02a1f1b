//! The torque limiter: the last stage before the motor, and the one that must never fail.
//!
//! For any input, NaN and infinities included, the output is finite and within `±torque`, given
//! finite, non-negative limits (those of a [`JointConfig`](crate::JointConfig) that passed its check: the limits
//! are tested once, when they are installed, not on every tick). On top of
//! that clamp, a speed governor (as ODrive's torque-mode velocity limit) bounds the torque in the
//! direction of motion to `damping·v + gain·(ceiling - v)`: below the ceiling that allows more than the
//! joint's own damping needs, at the ceiling exactly what holds the speed, above it less, so the joint
//! slows down. The ceiling is the speed limit, lowered near a range end to the speed from which the
//! joint can still stop at `range_decel` before the end (a soft limit that brakes actively), and zero
//! beyond it. Torque against the motion is never weakened, only clamped to `±torque`, and beyond a
//! range end no torque pushes further out.

use snake_protocol::{Limit, LimitSet};

use crate::math::{abs, all_finite, min, sqrt};

/// The joint's hard limits (thesis table 3.1) and the governor that enforces them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest motor torque, N m.
    pub torque: f32,
    /// Largest joint speed, rad/s.
    pub speed: f32,
    /// Range end, rad: the joint works in `±range`.
    pub range: f32,
    /// Deceleration the soft range limit plans with, rad/s².
    pub range_decel: f32,
    /// Governor gain, N m s/rad.
    pub gain: f32,
    /// The joint's viscous damping the governor compensates, N m s/rad.
    pub damping: f32,
}

/// The outcome of limiting one torque command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limited {
    /// The torque to apply, N m.
    pub torque: f32,
    /// Which limiters acted.
    pub limits: LimitSet,
    /// An input was NaN or infinite (the torque is then zero).
    pub non_finite: bool,
}

impl Limits {
    /// Limits `torque` for a joint at `angle` moving at `speed`.
    pub fn apply(&self, torque: f32, angle: f32, speed: f32) -> Limited {
        let mut limits = LimitSet::EMPTY;
        if !all_finite(torque, angle, speed) {
            return Limited { torque: 0.0, limits, non_finite: true };
        }
        // Work in the frame where the joint moves (or, at rest, pushes) towards +.
        let forward = speed > 0.0 || (speed == 0.0 && torque >= 0.0);
        let (x, v, room) =
            if forward { (torque, speed, self.range - angle) } else { (-torque, -speed, self.range + angle) };
        // The speed from which the joint stops at the range end, where it is below the limit (the
        // square root is only needed near a range end), and zero beyond it.
        let vmax = self.speed;
        let stop_sq = 2.0 * self.range_decel * room;
        let ceiling = if stop_sq >= vmax * vmax {
            vmax
        } else if room > 0.0 {
            sqrt(stop_sq)
        } else {
            0.0
        };
        let mut bound = self.damping * v + self.gain * (ceiling - v);
        if room <= 0.0 {
            bound = min(bound, 0.0);
        }
        let out = if x > bound {
            limits.insert(if ceiling < vmax { Limit::Range } else { Limit::Speed });
            bound
        } else {
            x
        };
        let out = if out > self.torque {
            limits.insert(Limit::Torque);
            self.torque
        } else if out < -self.torque {
            limits.insert(Limit::Torque);
            -self.torque
        } else if !out.is_nan() {
            out
        } else {
            // Absurd but finite inputs (a speed of 1e38) overflow the governor's bound to NaN.
            return Limited { torque: 0.0, limits, non_finite: true };
        };
        let mut out = if forward { out } else { -out };
        // Beyond a range end nothing pushes further out, not even over-speed braking.
        if abs(angle) >= self.range && ((angle > 0.0 && out > 0.0) || (angle < 0.0 && out < 0.0)) {
            out = 0.0;
            limits.insert(Limit::Range);
        }
        Limited { torque: out, limits, non_finite: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const LIMITS: Limits =
        Limits { torque: 6.5, speed: 1.1345, range: 0.7418, range_decel: 20.0, gain: 10.0, damping: 1.1 };

    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            -100.0f32..100.0,
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(f32::NEG_INFINITY),
            any::<f32>()
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(10_000))]

        #[test]
        fn output_is_always_within_the_torque_limit(t in any_f32(), a in any_f32(), s in any_f32()) {
            let out = LIMITS.apply(t, a, s);
            prop_assert!(out.torque.is_finite());
            prop_assert!(out.torque.abs() <= LIMITS.torque);
            if !(t.is_finite() && a.is_finite() && s.is_finite()) {
                prop_assert_eq!(out.torque, 0.0);
                prop_assert!(out.non_finite);
            }
        }

        #[test]
        fn never_pushes_beyond_a_range_end(t in -20.0f32..20.0, over in 0.0f32..1.0, s in -3.0f32..3.0) {
            let a = LIMITS.range + over;
            prop_assert!(LIMITS.apply(t, a, s).torque <= 0.0);
            prop_assert!(LIMITS.apply(t, -a, s).torque >= 0.0);
        }

        #[test]
        fn never_accelerates_beyond_the_speed_limit(t in -20.0f32..20.0, over in 0.0f32..5.0, a in -0.6f32..0.6) {
            // Above the limit the torque does not even cover the damping: the joint slows down.
            let s = LIMITS.speed + over;
            prop_assert!(LIMITS.apply(t, a, s).torque <= LIMITS.damping * s + 1e-4);
            prop_assert!(LIMITS.apply(t, a, -s).torque >= -LIMITS.damping * s - 1e-4);
        }

        #[test]
        fn braking_torque_is_never_weakened(t in 0.0f32..6.5, a in -0.74f32..0.74, s in 0.001f32..3.0) {
            prop_assert!(LIMITS.apply(-t, a, s).torque <= -t);
            prop_assert!(LIMITS.apply(t, a, -s).torque >= t);
        }

        #[test]
        fn free_motion_is_untouched(t in -6.5f32..6.5, a in -0.5f32..0.5, s in -0.2f32..0.2) {
            // Far from the range ends and slow, nothing is limited.
            prop_assert_eq!(LIMITS.apply(t, a, s).torque, t);
        }
    }

    #[test]
    fn clamping_is_flagged() {
        let out = LIMITS.apply(10.0, 0.0, 0.0);
        assert_eq!(out.torque, 6.5);
        assert!(out.limits.contains(Limit::Torque));
        let out = LIMITS.apply(1.0, LIMITS.range - 0.001, 0.5);
        assert!(out.torque < 0.0, "brakes before the end: {}", out.torque);
        assert!(out.limits.contains(Limit::Range));
        let out = LIMITS.apply(6.0, 0.0, LIMITS.speed);
        assert!(out.limits.contains(Limit::Speed));
        let out = LIMITS.apply(1.0, 0.0, f32::NAN);
        assert_eq!((out.torque, out.non_finite), (0.0, true));
    }
}
