//! Exponential gain scheduling, thesis eq. 5.1: `G = Gmin + (Gmax - Gmin) / e^p`,
//! `p = clamp(K |e|, 0, c)`. The gain is `Gmax` at zero error and falls towards
//! `Gmin + (Gmax - Gmin) e^-c` as the error grows, so large steps are driven softly and the last
//! stretch stiffly.

use crate::math::{abs, exp_neg, exp_neg_reduced};

/// One scheduled gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainSchedule {
    /// Gain at large error.
    pub min: f32,
    /// Gain at zero error.
    pub max: f32,
    /// Error sensitivity `K`, per unit of error.
    pub k: f32,
    /// Saturation of the exponent, `c`.
    pub c: f32,
}

impl GainSchedule {
    /// A constant gain.
    pub const fn fixed(gain: f32) -> Self {
        Self { min: gain, max: gain, k: 0.0, c: 0.0 }
    }

    /// The gain for `error`. A NaN error gives `min`, the cautious end.
    pub fn gain(&self, error: f32) -> f32 {
        self.at_weight(weight(self.k, self.c, error))
    }

    /// The gain at a weight from [`weight`]: P and I of one loop share `K` and `c`, so the
    /// exponential is computed once for both.
    pub fn at_weight(&self, w: f32) -> f32 {
        lerp(self.min, self.max, w)
    }
}

/// `min + (max - min) w`.
fn lerp(min: f32, max: f32, w: f32) -> f32 {
    min + (max - min) * w
}

/// `1 / e^p` with `p = clamp(K |error|, 0, c)`: 1 at zero error, `e^-c` at large error, 0 for NaN.
/// `K` and `c` are non-negative (the parameter table's ranges).
pub fn weight(k: f32, c: f32, error: f32) -> f32 {
    saturating(k * abs(error), c, exp_neg(c))
}

/// `e^-min(p, c)` for `p >= 0`, with `floor = e^-c` computed beforehand; 0 for NaN.
fn saturating(p: f32, c: f32, floor: f32) -> f32 {
    if p < c {
        exp_neg_reduced(p)
    } else if p >= c {
        floor
    } else {
        0.0
    }
}

/// The P and I schedules of one loop, which share `K` and `c`, ready to evaluate every tick: the
/// spans and the saturated weight `e^-c` are computed when the parameters are installed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopSchedule {
    k: f32,
    c: f32,
    floor: f32,
    kp: (f32, f32),
    ki: (f32, f32),
}

impl LoopSchedule {
    /// P from `kp.0` (large error) to `kp.1` (zero error), I likewise, on sensitivity `k` and
    /// saturation `c` (both non-negative).
    pub fn new(k: f32, c: f32, kp: (f32, f32), ki: (f32, f32)) -> Self {
        Self { k, c, floor: exp_neg(c), kp: (kp.0, kp.1 - kp.0), ki: (ki.0, ki.1 - ki.0) }
    }

    /// P and I gains for `error`, as [`GainSchedule::gain`] gives them.
    pub fn gains(&self, error: f32) -> (f32, f32) {
        let w = saturating(self.k * abs(error), self.c, self.floor);
        (self.kp.0 + self.kp.1 * w, self.ki.0 + self.ki.1 * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn matches_eq_5_1_and_stays_within_bounds(
            min in 0.0f32..10.0, span in 0.0f32..10.0, k in 0.0f32..50.0, c in 0.0f32..8.0, e in -2.0f32..2.0
        ) {
            let s = GainSchedule { min, max: min + span, k, c };
            let g = s.gain(e);
            let p = (k * e.abs()).clamp(0.0, c);
            let expected = min + span / p.exp();
            prop_assert!((g - expected).abs() <= 1e-3 * (1.0 + expected.abs()), "g {} expected {}", g, expected);
            prop_assert!(g >= min - 1e-4 && g <= min + span + 1e-4);
        }
    }

    #[test]
    fn endpoints() {
        let s = GainSchedule { min: 2.0, max: 10.0, k: 4.0, c: 3.0 };
        assert_eq!(s.gain(0.0), 10.0);
        let far = s.gain(100.0);
        assert!((far - (2.0 + 8.0 * (-3.0f32).exp())).abs() < 1e-3);
        assert_eq!(s.gain(f32::NAN), 2.0);
        assert_eq!(GainSchedule::fixed(3.0).gain(1.0), 3.0);
        assert_eq!(s.gain(f32::INFINITY), far);
    }

    proptest! {
        #[test]
        fn a_loop_schedule_gives_the_gain_schedules_bits(
            min in 0.0f32..10.0, span in 0.0f32..10.0, k in 0.0f32..50.0, c in 0.0f32..8.0, e in -2.0f32..2.0
        ) {
            let (p, i) = (GainSchedule { min, max: min + span, k, c }, GainSchedule { min: 0.5 * min, max: min + 2.0 * span, k, c });
            let both = LoopSchedule::new(k, c, (p.min, p.max), (i.min, i.max));
            prop_assert_eq!(both.gains(e), (p.gain(e), i.gain(e)));
        }
    }
}
