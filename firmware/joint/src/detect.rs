//! Fault detection for one joint: conditions that must persist for a time before a fault latches.

use snake_protocol::{Fault, FaultSet, Mode};

use crate::config::JointConfig;
use crate::math::abs;

/// One control period's evidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evidence {
    /// Mode during the period.
    pub mode: Mode,
    /// Measured angle, rad.
    pub angle: f32,
    /// Measured speed, rad/s.
    pub speed: f32,
    /// Measured motor current, A; it answers the torque applied in the previous period.
    pub current: f32,
    /// Torque applied in the previous period, N m.
    pub applied: f32,
    /// Position error in Position mode, rad (0 otherwise).
    pub position_error: f32,
    /// Shaped reference speed in Position mode, rad/s (0 otherwise).
    pub reference_speed: f32,
}

/// The detector's thresholds, derived from the configuration when it is installed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Thresholds {
    out_of_range: f32,
    overspeed: f32,
    stuck_torque: f32,
    stuck_speed: f32,
    stuck_error: f32,
    /// Stuck detection stops this far from a range end (which also stops the joint).
    free_angle: f32,
    stuck_s: f32,
    unpowered_torque: f32,
    /// The least current per N m of applied torque before the motor counts as starved.
    starved_per_nm: f32,
    unpowered_s: f32,
    sensor_invalid_ticks: f32,
}

/// The conditions' thresholds and timers (seconds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Detector {
    at: Thresholds,
    stuck_s: f32,
    unpowered_s: f32,
    invalid_ticks: u32,
}

impl Detector {
    /// A detector for `config`, with its timers at zero.
    pub fn new(config: &JointConfig) -> Self {
        let at = Thresholds {
            out_of_range: config.range + config.range_margin,
            overspeed: config.speed_limit * config.overspeed_factor,
            stuck_torque: config.stuck_torque,
            stuck_speed: config.stuck_speed,
            stuck_error: config.stuck_error,
            free_angle: config.range - config.stuck_error,
            stuck_s: config.stuck_s,
            unpowered_torque: config.unpowered_torque,
            starved_per_nm: config.unpowered_ratio / config.torque_constant,
            unpowered_s: config.unpowered_s,
            sensor_invalid_ticks: config.sensor_invalid_ticks,
        };
        Self { at, ..Self::default() }
    }

    /// Takes `config`'s thresholds; the timers run on (a parameter write mid-run does not restart
    /// them).
    pub fn retune(&mut self, config: &JointConfig) {
        self.at = Self::new(config).at;
    }

    /// Accounts for a period without a valid sensor reading; returns the fault once it persists.
    pub fn sensor_missing(&mut self) -> FaultSet {
        self.invalid_ticks = self.invalid_ticks.saturating_add(1);
        let mut f = FaultSet::EMPTY;
        if self.invalid_ticks as f32 >= self.at.sensor_invalid_ticks {
            f.insert(Fault::SensorInvalid);
        }
        f
    }

    /// Checks one period's evidence; returns the faults whose conditions now hold long enough.
    pub fn check(&mut self, e: &Evidence, dt: f32) -> FaultSet {
        let at = &self.at;
        self.invalid_ticks = 0;
        let mut faults = FaultSet::EMPTY;
        let (angle, speed, applied) = (abs(e.angle), abs(e.speed), abs(e.applied));
        if angle > at.out_of_range {
            faults.insert(Fault::OutOfRange);
        }
        if speed > at.overspeed {
            faults.insert(Fault::OverSpeed);
        }
        // Stuck: torque applied but no motion, away from a range end, and in Position mode only
        // while the joint has somewhere to go.
        let stuck = applied > at.stuck_torque
            && speed < at.stuck_speed
            && angle < at.free_angle
            && match e.mode {
                Mode::Position => {
                    abs(e.position_error) > at.stuck_error || abs(e.reference_speed) > at.stuck_speed
                }
                Mode::Speed | Mode::Torque => true,
                Mode::Off => false,
            };
        self.stuck_s = if stuck { self.stuck_s + dt } else { 0.0 };
        if self.stuck_s >= at.stuck_s {
            faults.insert(Fault::Stuck);
        }
        // Unpowered: torque commanded, but the motor draws far less current than it should.
        let unpowered = applied > at.unpowered_torque
            && e.mode != Mode::Off
            && abs(e.current) < at.starved_per_nm * applied;
        self.unpowered_s = if unpowered { self.unpowered_s + dt } else { 0.0 };
        if self.unpowered_s >= at.unpowered_s {
            faults.insert(Fault::Unpowered);
        }
        faults
    }

    /// Forgets the timers (after faults are cleared); the thresholds stay.
    pub fn reset(&mut self) {
        *self = Self { at: self.at, ..Self::default() };
    }
}
