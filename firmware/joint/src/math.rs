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

pub(crate) fn exp(x: f32) -> f32 {
    F32Ext::exp(x)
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

    #[test]
    fn sqrt_edges() {
        assert_eq!(super::sqrt(0.0), 0.0);
        assert!(super::sqrt(-1.0).is_nan());
        assert_eq!(super::sqrt(f32::INFINITY), f32::INFINITY);
    }
}
