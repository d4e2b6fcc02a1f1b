//! PID with conditional-integration anti-windup and derivative on measurement.
//!
//! The integral is kept in output units and clamped to the output range, so it stays bounded for any
//! error sequence; while the output saturates, error that would drive it further is not integrated.

use crate::math::clamp;

/// Gains of one update; P and I come from the schedule, D is fixed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Proportional gain.
    pub kp: f32,
    /// Integral gain, per second.
    pub ki: f32,
    /// Derivative gain, seconds, applied to the measurement's rate.
    pub kd: f32,
}

/// A PID loop's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pid {
    integral: f32,
}

/// The output of one update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidOutput {
    /// The command, within the limit.
    pub value: f32,
    /// The unclamped command exceeded the limit.
    pub saturated: bool,
}

impl Pid {
    /// One update: `error` is setpoint minus measurement, `rate` the measurement's time derivative,
    /// `limit` the symmetric output bound.
    pub fn update(&mut self, error: f32, rate: f32, gains: Gains, dt: f32, limit: f32) -> PidOutput {
        let candidate = clamp(self.integral + gains.ki * error * dt, -limit, limit);
        let raw = gains.kp * error + candidate - gains.kd * rate;
        // Integrate unless the output saturates and the error would drive it further out. The
        // integral stays finite: it only takes a clamped candidate, and never one from a NaN.
        let (value, saturated, integrate) = if raw > limit {
            (limit, true, error < 0.0)
        } else if raw < -limit {
            (-limit, true, error > 0.0)
        } else if !raw.is_nan() {
            (raw, false, true)
        } else {
            (0.0, true, false)
        };
        if integrate {
            self.integral = candidate;
        }
        PidOutput { value, saturated }
    }

    /// Presets the integral so the next output starts at `output` (bumpless transfer).
    pub fn preset(&mut self, output: f32, limit: f32) {
        self.integral = if output.is_finite() { clamp(output, -limit, limit) } else { 0.0 };
    }

    /// The integral term, in output units.
    pub fn integral(&self) -> f32 {
        self.integral
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn integrator_stays_bounded_under_saturation(
            errors in proptest::collection::vec(-1e3f32..1e3, 1..400),
            kp in 0.0f32..50.0, ki in 0.0f32..500.0, kd in 0.0f32..1.0, limit in 0.1f32..10.0,
        ) {
            let mut pid = Pid::default();
            for e in errors {
                let out = pid.update(e, e * 0.1, Gains { kp, ki, kd }, 0.005, limit);
                prop_assert!(out.value.abs() <= limit);
                prop_assert!(pid.integral().abs() <= limit);
            }
        }
    }

    #[test]
    fn integral_does_not_wind_up_while_saturated() {
        let mut pid = Pid::default();
        let g = Gains { kp: 10.0, ki: 5.0, kd: 0.0 };
        for _ in 0..1000 {
            pid.update(1.0, 0.0, g, 0.01, 2.0);
        }
        // P alone saturates, so the integral stopped growing long ago.
        assert!(pid.integral() < 0.1, "integral {}", pid.integral());
        // When the error reverses the output leaves saturation at once.
        let out = pid.update(-0.1, 0.0, g, 0.01, 2.0);
        assert!(out.value < 0.0);
    }

    #[test]
    fn preset_makes_the_transfer_bumpless() {
        let mut pid = Pid::default();
        pid.preset(1.5, 6.5);
        let out = pid.update(0.0, 0.0, Gains { kp: 3.0, ki: 1.0, kd: 0.1 }, 0.005, 6.5);
        assert_eq!(out.value, 1.5);
    }
}
