//! Fixed-point requantisation as TensorFlow Lite Micro and CMSIS-NN define it for int16 activations
//! with 64-bit accumulators: a real multiplier `M = m * 2^shift` with `m` a Q31 mantissa in
//! [0.5, 1), which TFLM's 64-bit `MultiplyByQuantizedMultiplier` reduces to Q15 and applies with one
//! multiply, one rounding (half up) and one shift. Same rounding as theirs, so a model checked against
//! their reference kernels gives the same integers here. Only `M < 1` (shift <= 0) is accepted: an
//! output scale finer than the accumulator's resolution buys nothing and the quantizer never makes one.

use serde::{Deserialize, Serialize};

/// Smallest non-zero Q31 mantissa (0.5).
pub const MANTISSA_MIN: i32 = 1 << 30;
/// Most negative shift (a right shift by 31).
pub const SHIFT_MIN: i8 = -31;
/// Largest shift: none (`M < 1`).
pub const SHIFT_MAX: i8 = 0;
/// Accumulators [`Requant::apply`] takes: `|x| < 2^47`, as TFLM requires, so that the product with
/// a Q15 mantissa stays inside an i64.
pub const ACC_LIMIT: i64 = 1 << 47;

/// A real multiplier `multiplier / 2^31 * 2^shift`; `multiplier` is 0 or in `[2^30, 2^31)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Requant {
    /// Q31 mantissa.
    pub multiplier: i32,
    /// Power of two, positive to the left.
    pub shift: i8,
}

impl Requant {
    /// Whether the mantissa is normalised (or zero) and the shift in `SHIFT_MIN..=SHIFT_MAX`.
    pub fn is_valid(self) -> bool {
        (self.multiplier == 0 || self.multiplier >= MANTISSA_MIN)
            && (SHIFT_MIN..=SHIFT_MAX).contains(&self.shift)
    }

    /// `x * M` for `|x| <` [`ACC_LIMIT`], rounded as TFLM's 64-bit `MultiplyByQuantizedMultiplier`
    /// (a positive shift, never valid, is taken as 0).
    pub fn apply(self, x: i64) -> i64 {
        Prepared::new(self).apply(x)
    }
}

/// A [`Requant`] with its Q15 mantissa, shift and rounding worked out once, for the per-output loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Prepared {
    multiplier: i64,
    shift: u32,
}

impl Prepared {
    /// The constants of `r`.
    pub(crate) fn new(r: Requant) -> Self {
        // TFLM's reduction: round the Q31 mantissa to Q15, saturating just below 1.
        let multiplier =
            if r.multiplier < 0x7FFF_0000 { (i64::from(r.multiplier) + (1 << 15)) >> 16 } else { 0x7FFF };
        Self { multiplier, shift: 15 + i32::from(r.shift.min(0)).unsigned_abs() }
    }

    /// `round(x * m / 2^shift)`, ties upwards; exact for `|x| <` [`ACC_LIMIT`] (wrapping beyond,
    /// which the layer's bias and width bounds rule out).
    pub(crate) fn apply(self, x: i64) -> i64 {
        x.wrapping_mul(self.multiplier).wrapping_add(1 << (self.shift - 1)) >> self.shift
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The real product, rounded half up, as a wide reference.
    fn exact(x: i64, r: Requant) -> f64 {
        x as f64 * f64::from(r.multiplier) / 2f64.powi(31 - i32::from(r.shift))
    }

    #[test]
    fn reference_values() {
        // 0.5 * 3 = 1.5 rounds up, -1.5 rounds up to -1: TFLM's `(x * m + round) >> shift`.
        assert_eq!(Requant { multiplier: 1 << 30, shift: 0 }.apply(3), 2);
        assert_eq!(Requant { multiplier: 1 << 30, shift: 0 }.apply(-3), -1);
        assert_eq!(Requant { multiplier: 1 << 30, shift: -1 }.apply(8), 2);
        assert_eq!(Requant { multiplier: 0, shift: 0 }.apply(ACC_LIMIT - 1), 0);
        // A mantissa within 2^-16 of 1 saturates to 0x7FFF / 2^15.
        assert_eq!(Requant { multiplier: i32::MAX, shift: 0 }.apply(1 << 15), 0x7FFF);
        assert_eq!(Requant { multiplier: i32::MAX, shift: SHIFT_MIN }.apply(ACC_LIMIT - 1), 2 * 0x7FFF);
    }

    #[test]
    fn validity() {
        assert!(Requant { multiplier: 0, shift: 0 }.is_valid());
        assert!(Requant { multiplier: i32::MAX, shift: SHIFT_MIN }.is_valid());
        assert!(!Requant { multiplier: (1 << 30) - 1, shift: 0 }.is_valid());
        assert!(!Requant { multiplier: -(1 << 30), shift: 0 }.is_valid());
        assert!(!Requant { multiplier: 1 << 30, shift: SHIFT_MAX + 1 }.is_valid());
        assert!(!Requant { multiplier: 1 << 30, shift: SHIFT_MIN - 1 }.is_valid());
    }

    proptest! {
        /// The Q15 mantissa is within 2^-16 of the Q31 one (relative, at least 0.5), and one rounding
        /// adds half a unit: the result is within `0.5 + |exact| * 2^-15` of the real product.
        #[test]
        fn within_the_q15_bound_of_exact(x in -ACC_LIMIT + 1..ACC_LIMIT, m in MANTISSA_MIN..=i32::MAX, shift in SHIFT_MIN..=0i8) {
            let r = Requant { multiplier: m, shift };
            let e = exact(x, r);
            prop_assert!((r.apply(x) as f64 - e).abs() <= 0.5 + e.abs() * 2f64.powi(-15) + 1e-6 * e.abs().max(1.0));
        }

        #[test]
        fn odd_symmetric_up_to_ties(x in -ACC_LIMIT + 1..ACC_LIMIT, m in MANTISSA_MIN..=i32::MAX, shift in SHIFT_MIN..=0i8) {
            let r = Requant { multiplier: m, shift };
            prop_assert!((r.apply(x) + r.apply(-x)).abs() <= 1);
        }
    }
}
