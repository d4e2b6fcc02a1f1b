//! The serpenoid gait, the one definition both sides compute: the brain sends its angles as
//! setpoints, host-sim's built-in PD follows it, and robot specs and the CLI set its parameters.
//!
//! Joint `j` (0 = behind the head) follows `θ_j(t) = A sin(2π f t - j β) + γ`: a wave that travels
//! from head to tail, which pushes the body forward on anisotropic friction. `γ` turns. The phase
//! is wrapped to one turn before the sine, so an f32 clock keeps its precision over long runs, and
//! the sine is micromath's, so host and MCU agree to the bit.

use core::f32::consts::TAU;
use core::fmt;

use micromath::F32Ext;
use serde::{Deserialize, Serialize};

/// Serpenoid gait parameters, in the units a user writes them in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Serpenoid {
    /// Amplitude A, deg.
    pub amplitude_deg: f32,
    /// Frequency f, Hz.
    pub frequency_hz: f32,
    /// Phase lag β between consecutive joints, deg.
    pub phase_lag_deg: f32,
    /// Offset γ, deg (non-zero turns).
    pub offset_deg: f32,
}

impl Default for Serpenoid {
    /// The simulator's reference gait: 30 deg, 0.33 Hz, 60 deg of lag.
    fn default() -> Self {
        Self { amplitude_deg: 30.0, frequency_hz: 0.33, phase_lag_deg: 60.0, offset_deg: 0.0 }
    }
}

/// Why a gait does not fit a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitError {
    /// A parameter is not finite, or the amplitude or the frequency is negative.
    Invalid(Serpenoid),
    /// Amplitude plus offset leave the joint's range.
    OutOfRange {
        /// A + |γ|, deg.
        reach_deg: f32,
        /// The joint's range, ± deg.
        range_deg: f32,
    },
    /// The peak joint speed 2π f A is over the joint's speed limit.
    TooFast {
        /// 2π f A, deg/s.
        peak_deg_s: f32,
        /// The limit, deg/s.
        limit_deg_s: f32,
    },
}

impl fmt::Display for GaitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Invalid(g) => {
                write!(f, "gait parameters must be finite, amplitude and frequency >= 0: {g:?}")
            }
            Self::OutOfRange { reach_deg, range_deg } => {
                write!(f, "amplitude + |offset| = {reach_deg} deg exceeds the {range_deg} deg joint range")
            }
            Self::TooFast { peak_deg_s, limit_deg_s } => write!(
                f,
                "peak joint speed 2π f A = {peak_deg_s:.1} deg/s exceeds the {limit_deg_s} deg/s limit; lower the amplitude or frequency"
            ),
        }
    }
}

impl core::error::Error for GaitError {}

impl Serpenoid {
    /// Checks the gait against the joint's range and speed limit (deg, deg/s).
    pub fn validate(&self, range_deg: f32, speed_limit_deg_s: f32) -> Result<(), GaitError> {
        let finite = [self.amplitude_deg, self.frequency_hz, self.phase_lag_deg, self.offset_deg]
            .iter()
            .all(|v| v.is_finite());
        if !finite || self.amplitude_deg < 0.0 || self.frequency_hz < 0.0 {
            return Err(GaitError::Invalid(*self));
        }
        let reach_deg = self.amplitude_deg + F32Ext::abs(self.offset_deg);
        if reach_deg > range_deg {
            return Err(GaitError::OutOfRange { reach_deg, range_deg });
        }
        let peak_deg_s = self.peak_speed_deg_s();
        if peak_deg_s > speed_limit_deg_s {
            return Err(GaitError::TooFast { peak_deg_s, limit_deg_s: speed_limit_deg_s });
        }
        Ok(())
    }

    /// Whether the gait undulates at all.
    pub fn undulates(&self) -> bool {
        self.amplitude_deg != 0.0
    }

    /// Peak joint speed 2π f A, deg/s.
    pub fn peak_speed_deg_s(&self) -> f32 {
        TAU * self.frequency_hz * F32Ext::abs(self.amplitude_deg)
    }

    /// Joint `j`'s angle at `t` seconds, rad.
    pub fn angle(&self, j: usize, t: f32) -> f32 {
        self.amplitude_deg.to_radians() * F32Ext::sin(self.phase(j, t)) + self.offset_deg.to_radians()
    }

    /// Joint `j`'s speed at `t` seconds, rad/s.
    pub fn speed(&self, j: usize, t: f32) -> f32 {
        self.amplitude_deg.to_radians() * self.omega() * F32Ext::cos(self.phase(j, t))
    }

    /// Joint `j`'s angle and speed at `t` seconds: the reference a joint controller tracks.
    pub fn reference(&self, j: usize, t: f32) -> (f32, f32) {
        (self.angle(j, t), self.speed(j, t))
    }

    fn omega(&self) -> f32 {
        TAU * self.frequency_hz
    }

    /// `ω t - j β`, wrapped to `[0, 2π)`.
    fn phase(&self, j: usize, t: f32) -> f32 {
        let mut phase = self.omega() * t - j as f32 * self.phase_lag_deg.to_radians();
        phase -= TAU * F32Ext::floor(phase / TAU);
        phase
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wave_travels_from_head_to_tail_within_micromaths_accuracy() {
        let g = Serpenoid::default();
        let (a, omega, beta) = (30f32.to_radians(), TAU * 0.33, 60f32.to_radians());
        for j in 0..8 {
            for k in 0..2000 {
                let t = k as f32 * 0.013;
                let exact =
                    f64::from(a) * (f64::from(omega) * f64::from(t) - j as f64 * f64::from(beta)).sin();
                let (angle, speed) = g.reference(j, t);
                assert!((f64::from(angle) - exact).abs() < 1.2e-3 * f64::from(a), "joint {j}, t {t}");
                let exact_speed = f64::from(a * omega)
                    * (f64::from(omega) * f64::from(t) - j as f64 * f64::from(beta)).cos();
                assert!(
                    (f64::from(speed) - exact_speed).abs() < 1.2e-3 * f64::from(a * omega),
                    "joint {j}, t {t}"
                );
            }
        }
        // One period later, the same angle: the wrapped phase loses nothing over an hour's clock.
        let period = 1.0 / 0.33;
        let late = 3600.0 - (3600.0 % period);
        assert!((g.angle(3, late + 0.5) - g.angle(3, 0.5)).abs() < 2e-3);
    }

    #[test]
    fn validation_names_what_is_wrong() {
        let g = Serpenoid::default();
        assert_eq!(g.validate(90.0, 100.0), Ok(()));
        assert_eq!(
            Serpenoid { offset_deg: -70.0, ..g }.validate(90.0, 100.0),
            Err(GaitError::OutOfRange { reach_deg: 100.0, range_deg: 90.0 })
        );
        assert!(matches!(g.validate(90.0, 50.0), Err(GaitError::TooFast { limit_deg_s: 50.0, .. })));
        assert!(matches!(
            Serpenoid { frequency_hz: f32::NAN, ..g }.validate(90.0, 100.0),
            Err(GaitError::Invalid(_))
        ));
        assert!(matches!(
            Serpenoid { amplitude_deg: -1.0, ..g }.validate(90.0, 100.0),
            Err(GaitError::Invalid(_))
        ));
        let still = Serpenoid { amplitude_deg: 0.0, ..g };
        assert!(!still.undulates() && g.undulates());
        assert_eq!(still.reference(4, 12.5), (0.0, 0.0));
    }
}
