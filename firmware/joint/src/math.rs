//! The float functions the controller uses, from micromath, called explicitly so that host tests and
//! the MCU compute the same bits (std's inherent methods would win under `cargo test`).

use micromath::F32Ext;

/// Square root to f32 precision: micromath's estimate (up to about 10 % off) refined by three
/// Newton steps, which are plain f32 arithmetic and so give the same bits on every target.
pub(crate) fn sqrt(x: f32) -> f32 {
    if x <= 0.0 || !x.is_finite() {
        return if x == 0.0 || x == f32::INFINITY { x } else { f32::NAN };
    }
    let mut y = F32Ext::sqrt(x);
    y = 0.5 * (y + x / y);
    y = 0.5 * (y + x / y);
    0.5 * (y + x / y)
}

/// `e^-p` for `p >= 0`: `2^-(p log2 e)` split into the nearest integer power of two, set in the
/// exponent bits, and a fraction in [-1/2, 1/2] from a degree-6 Taylor polynomial (relative error
/// about 1e-7). Plain f32 arithmetic and bit operations: the same bits on every target, and a
/// fraction of micromath's `exp` on a Cortex-M4.
pub(crate) fn exp_neg(p: f32) -> f32 {
    let x = p * core::f32::consts::LOG2_E;
    if x.is_nan() {
        return f32::NAN;
    }
    if x >= 126.0 {
        return 0.0;
    }
    exp_neg_reduced(max(p, 0.0))
}

/// [`exp_neg`] for `0 <= p < 87` (where `e^-p` is a normal f32), without its range checks: for
/// callers that know the range, such as the gain schedule every tick.
pub(crate) fn exp_neg_reduced(p: f32) -> f32 {
    let x = p * core::f32::consts::LOG2_E;
    let n = (x + 0.5) as i32; // nearest: x >= 0
    let f = x - n as f32; // in [-1/2, 1/2]
    // 2^-f = e^(-f ln 2).
    let y = -f * core::f32::consts::LN_2;
    let poly = 1.0
        + y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (1.0 / 120.0 + y * (1.0 / 720.0))))));
    poly * f32::from_bits(((127 - n) as u32) << 23)
}

/// Whether `a`, `b` and `c` are all finite, by one comparison: `x - x` is exactly 0 for a finite
/// `x` and NaN for an infinity or a NaN, and a NaN anywhere makes the sum NaN. Three
/// `is_finite` tests are three integer compares after three moves out of the FPU.
#[allow(clippy::eq_op, reason = "x - x is the test: 0 for finite x, NaN otherwise")]
pub(crate) fn all_finite(a: f32, b: f32, c: f32) -> bool {
    (a - a) + (b - b) + (c - c) == 0.0
}

pub(crate) fn sin(x: f32) -> f32 {
    F32Ext::sin(x)
}

pub(crate) fn cos(x: f32) -> f32 {
    F32Ext::cos(x)
}

pub(crate) fn abs(x: f32) -> f32 {
    F32Ext::abs(x)
}

/// The larger of `a` and `b`, by one comparison: `f32::max` is a library call (`fmaxf`) on a
/// Cortex-M4, whose FPU has no max instruction. Callers pass finite values.
pub(crate) fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// The smaller of `a` and `b`, by one comparison (see [`max`]).
pub(crate) fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `x` clamped into `[lo, hi]`; NaN stays NaN, so callers check finiteness first.
pub(crate) fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// +1, -1, or 0 for zero.
pub(crate) fn sign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn sqrt_is_accurate(x in 1e-6f32..1e6) {
            let y = super::sqrt(x);
            prop_assert!((y - x.sqrt()).abs() <= 2.0 * f32::EPSILON * x.sqrt(), "sqrt({}) = {}", x, y);
        }
    }

    proptest! {
        #[test]
        fn exp_neg_is_accurate(p in 0.0f32..20.0) {
            let (got, want) = (super::exp_neg(p), (-p).exp());
            prop_assert!((got - want).abs() <= 2e-6 * want + 1e-30, "e^-{} = {} not {}", p, got, want);
        }
    }

    #[test]
    fn exp_neg_edges() {
        assert_eq!(super::exp_neg(0.0), 1.0);
        assert_eq!(super::exp_neg(1000.0), 0.0);
        assert_eq!(super::exp_neg(f32::INFINITY), 0.0);
        assert!(super::exp_neg(f32::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn all_finite_is_three_is_finite_tests(a in any::<f32>(), b in any::<f32>(), c in any::<f32>()) {
            prop_assert_eq!(super::all_finite(a, b, c), a.is_finite() && b.is_finite() && c.is_finite());
        }
    }

    #[test]
    fn all_finite_edges() {
        let odd = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
        assert!(super::all_finite(f32::MAX, f32::MIN, -0.0));
        for x in odd {
            assert!(
                !super::all_finite(x, 0.0, 0.0)
                    && !super::all_finite(0.0, x, 0.0)
                    && !super::all_finite(1.0, 1.0, x)
            );
        }
        assert!(!super::all_finite(f32::INFINITY, f32::NEG_INFINITY, 0.0));
    }

    #[test]
    fn sqrt_edges() {
        assert_eq!(super::sqrt(0.0), 0.0);
        assert!(super::sqrt(-1.0).is_nan());
        assert_eq!(super::sqrt(f32::INFINITY), f32::INFINITY);
    }
}
