//! Fixed-point requantisation as TensorFlow Lite Micro and CMSIS-NN define it: a real multiplier
//! `M = m * 2^shift` with `m` a Q31 mantissa in [0.5, 1), applied by a rounding doubling high multiply
//! and a rounding right shift. Same rounding as theirs, so a model checked against their reference
//! kernels gives the same integers here. Only `M < 1` (shift <= 0) is accepted: an output scale finer
//! than the accumulator's resolution buys nothing, the quantizer never makes one, and the inner loop
//! is spared TFLM's left shift.

use serde::{Deserialize, Serialize};

/// Smallest non-zero Q31 mantissa (0.5).
pub const MANTISSA_MIN: i32 = 1 << 30;
/// Most negative shift (a right shift by 31).
pub const SHIFT_MIN: i8 = -31;
/// Largest shift: none (`M < 1`).
pub const SHIFT_MAX: i8 = 0;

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

    /// `x * M`, rounded as TFLM's `MultiplyByQuantizedMultiplier` (a positive shift, never valid, is
    /// taken as 0).
    pub fn apply(self, x: i32) -> i32 {
        rounding_divide_by_pot(saturating_rounding_doubling_high_mul(x, self.multiplier), self.right_shift())
    }

    /// The right shift, `-shift`.
    pub fn right_shift(self) -> u32 {
        i32::from(self.shift.min(0)).unsigned_abs()
    }
}

/// A valid [`Requant`] with the constants of its shift worked out once, for the per-output loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Prepared {
    multiplier: i32,
    exponent: u32,
    mask: i32,
}

impl Prepared {
    /// The constants of `r` (valid: checked by the caller).
    pub(crate) fn new(r: Requant) -> Self {
        let exponent = r.right_shift().min(31);
        Self { multiplier: r.multiplier, exponent, mask: ((1i64 << exponent) - 1) as i32 }
    }

    /// The same as [`Requant::apply`] (test): a valid multiplier is never `i32::MIN`, so the
    /// saturating case of the high multiply cannot arise and is not tested for.
    pub(crate) fn apply(self, x: i32) -> i32 {
        let ab = i64::from(x) * i64::from(self.multiplier);
        let nudge = if ab >= 0 { 1i64 << 30 } else { 1 - (1i64 << 30) };
        let high = ((ab + nudge) / (1i64 << 31)) as i32;
        let threshold = (self.mask >> 1) + i32::from(high < 0);
        (high >> self.exponent) + i32::from(high & self.mask > threshold)
    }
}

/// gemmlowp's `SaturatingRoundingDoublingHighMul`: `round(a * b / 2^31)`, ties upwards, with the
/// one overflowing case (`MIN * MIN`) saturated.
pub fn saturating_rounding_doubling_high_mul(a: i32, b: i32) -> i32 {
    if a == i32::MIN && b == i32::MIN {
        return i32::MAX;
    }
    let ab = i64::from(a) * i64::from(b);
    let nudge = if ab >= 0 { 1i64 << 30 } else { 1 - (1i64 << 30) };
    // Truncating division, as the C reference; `>>` would round negative values the other way.
    ((ab + nudge) / (1i64 << 31)) as i32
}

/// gemmlowp's `RoundingDivideByPOT`: `x / 2^exponent` rounded to nearest, ties away from zero;
/// `exponent` is at most 31 (larger values are treated as 31).
pub fn rounding_divide_by_pot(x: i32, exponent: u32) -> i32 {
    let exponent = exponent.min(31);
    let mask = ((1i64 << exponent) - 1) as i32;
    let remainder = x & mask;
    let threshold = (mask >> 1) + i32::from(x < 0);
    (x >> exponent) + i32::from(remainder > threshold)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The exact real result, rounded half away from zero, as a wide reference.
    fn exact(x: i32, r: Requant) -> i64 {
        let num = i128::from(x) * i128::from(r.multiplier);
        let den_log2 = 31 - i32::from(r.shift);
        let den = 1i128 << den_log2;
        let q = (num.abs() + den / 2) / den;
        (if num < 0 { -q } else { q }) as i64
    }

    #[test]
    fn reference_values() {
        assert_eq!(saturating_rounding_doubling_high_mul(i32::MIN, i32::MIN), i32::MAX);
        assert_eq!(saturating_rounding_doubling_high_mul(1 << 30, 1 << 30), 1 << 29);
        assert_eq!(rounding_divide_by_pot(5, 1), 3);
        assert_eq!(rounding_divide_by_pot(-5, 1), -3);
        assert_eq!(rounding_divide_by_pot(-4, 1), -2);
        assert_eq!(rounding_divide_by_pot(7, 0), 7);
        assert_eq!(rounding_divide_by_pot(i32::MIN, 31), -1);
        assert_eq!(Requant { multiplier: 1 << 30, shift: 0 }.apply(3), 2);
        // Ties of the high multiply go up (towards +inf), as in gemmlowp: -1.5 gives -1.
        assert_eq!(Requant { multiplier: 1 << 30, shift: 0 }.apply(-3), -1);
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
        /// Two roundings (the high multiply, then the shift) stay within one unit of the exact product.
        #[test]
        fn within_one_of_exact(x in -(1i32 << 30)..(1 << 30), m in MANTISSA_MIN..=i32::MAX, shift in SHIFT_MIN..=0i8) {
            let r = Requant { multiplier: m, shift };
            prop_assert!((i64::from(r.apply(x)) - exact(x, r)).abs() <= 1);
        }

        #[test]
        fn prepared_is_the_same(x in any::<i32>(), m in MANTISSA_MIN..=i32::MAX, shift in SHIFT_MIN..=0i8, zero in any::<bool>()) {
            let r = Requant { multiplier: if zero { 0 } else { m }, shift };
            prop_assert_eq!(Prepared::new(r).apply(x), r.apply(x));
        }

        #[test]
        fn odd_symmetric_up_to_ties(x in -(1i32 << 30)..(1 << 30), m in MANTISSA_MIN..=i32::MAX, shift in SHIFT_MIN..=0i8) {
            let r = Requant { multiplier: m, shift };
            prop_assert!((r.apply(x) + r.apply(-x)).abs() <= 1);
        }
    }
}
