//! Filters: a biquad notch on the torque command and a first-order low-pass differentiator.

use crate::math::{cos, sin};

const PI: f32 = core::f32::consts::PI;

/// A biquad in direct form I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    b: [f32; 3],
    a: [f32; 2],
    x: [f32; 2],
    y: [f32; 2],
}

impl Biquad {
    /// A filter that passes its input unchanged.
    pub const IDENTITY: Self = Self { b: [1.0, 0.0, 0.0], a: [0.0, 0.0], x: [0.0; 2], y: [0.0; 2] };

    /// A notch at `centre_hz` with -3 dB bandwidth `width_hz`, sampled at `sample_hz` (RBJ cookbook).
    /// `None` unless `0 < centre_hz < sample_hz / 2` and `width_hz > 0`.
    pub fn notch(centre_hz: f32, width_hz: f32, sample_hz: f32) -> Option<Self> {
        let valid = centre_hz > 0.0 && centre_hz < 0.5 * sample_hz && width_hz > 0.0 && sample_hz.is_finite();
        if !valid {
            return None;
        }
        let w0 = 2.0 * PI * centre_hz / sample_hz;
        let q = centre_hz / width_hz;
        let alpha = sin(w0) / (2.0 * q);
        let a0 = 1.0 + alpha;
        let c = -2.0 * cos(w0) / a0;
        Some(Self { b: [1.0 / a0, c, 1.0 / a0], a: [c, (1.0 - alpha) / a0], x: [0.0; 2], y: [0.0; 2] })
    }

    /// Filters one sample. A non-finite result resets the state and passes the input through.
    pub fn step(&mut self, x: f32) -> f32 {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let y = b0 * x + b1 * self.x[0] + b2 * self.x[1] - a1 * self.y[0] - a2 * self.y[1];
        if !y.is_finite() {
            self.reset(x);
            return x;
        }
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }

    /// Sets the state as if `value` had been applied forever (for a bumpless start).
    pub fn reset(&mut self, value: f32) {
        let v = if value.is_finite() { value } else { 0.0 };
        let dc = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        self.x = [v; 2];
        self.y = [v * dc; 2];
    }
}

/// Differentiates a signal and low-passes the result (first order, cutoff `cutoff_hz`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Differentiator {
    alpha: f32,
    /// The last sample; NaN before the first, so the first rate is NaN and reads as 0.
    last: f32,
    rate: f32,
}

impl Differentiator {
    /// A differentiator for samples `dt` apart with a low-pass at `cutoff_hz`.
    pub fn new(cutoff_hz: f32, dt: f32) -> Self {
        let rc = 1.0 / (2.0 * PI * cutoff_hz);
        let alpha = dt / (rc + dt);
        Self { alpha: if alpha.is_finite() { alpha } else { 1.0 }, last: f32::NAN, rate: 0.0 }
    }

    /// The filtered rate after sample `x`. A non-finite rate (the first sample, or one after a
    /// non-finite sample) restarts the filter at 0.
    pub fn step(&mut self, x: f32, dt: f32) -> f32 {
        let raw = (x - self.last) / dt;
        let rate = self.rate + self.alpha * (raw - self.rate);
        self.rate = if rate.is_finite() { rate } else { 0.0 };
        self.last = x;
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gain in dB of `filter` for a sine at `hz`, measured over the second half of 4 s of samples.
    fn measured_gain_db(mut filter: Biquad, hz: f32, fs: f32) -> f32 {
        let n = (4.0 * fs) as usize;
        let (mut in_sq, mut out_sq) = (0.0f64, 0.0f64);
        for i in 0..n {
            let x = (2.0 * PI * hz * i as f32 / fs).sin();
            let y = filter.step(x);
            if i >= n / 2 {
                in_sq += f64::from(x * x);
                out_sq += f64::from(y * y);
            }
        }
        (10.0 * (out_sq / in_sq).log10()) as f32
    }

    #[test]
    fn notch_attenuates_the_centre_and_passes_a_tenth_of_it() {
        let fs = 1000.0;
        for (centre, width) in [(50.0, 10.0), (80.0, 20.0), (30.0, 6.0)] {
            let notch = Biquad::notch(centre, width, fs).unwrap();
            let at_centre = measured_gain_db(notch, centre, fs);
            let at_tenth = measured_gain_db(notch, centre / 10.0, fs);
            assert!(at_centre < -20.0, "{centre} Hz: {at_centre} dB at the centre");
            assert!(at_tenth.abs() < 1.0, "{centre} Hz: {at_tenth} dB at a tenth");
        }
    }

    #[test]
    fn notch_refuses_impossible_settings() {
        assert!(Biquad::notch(600.0, 10.0, 1000.0).is_none());
        assert!(Biquad::notch(50.0, 0.0, 1000.0).is_none());
        assert!(Biquad::notch(f32::NAN, 10.0, 1000.0).is_none());
    }

    #[test]
    fn reset_holds_a_constant_without_a_bump() {
        let mut notch = Biquad::notch(50.0, 10.0, 1000.0).unwrap();
        notch.reset(2.0);
        for _ in 0..10 {
            assert!((notch.step(2.0) - 2.0).abs() < 1e-4);
        }
    }

    #[test]
    fn differentiator_finds_a_ramp_slope() {
        let mut d = Differentiator::new(20.0, 0.001);
        let mut rate = 0.0;
        for i in 0..500 {
            rate = d.step(3.0 * i as f32 * 0.001, 0.001);
        }
        assert!((rate - 3.0).abs() < 1e-2, "rate {rate}");
    }

    #[test]
    fn differentiator_restarts_after_a_bad_sample() {
        let mut d = Differentiator::new(20.0, 0.001);
        assert_eq!(d.step(5.0, 0.001), 0.0, "no rate from one sample");
        assert!(d.step(5.001, 0.001) > 0.0);
        assert_eq!(d.step(f32::NAN, 0.001), 0.0);
        assert_eq!(d.step(5.0, 0.001), 0.0, "none from a NaN before it either");
        assert!(d.step(4.999, 0.001) < 0.0);
    }
}
