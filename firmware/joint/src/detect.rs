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

/// Timers of the persistent conditions, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Detector {
    stuck_s: f32,
    /// Angle when the current stretch of pushing began.
    stuck_from: f32,
    unpowered_s: f32,
    invalid_ticks: u32,
}

impl Detector {
    /// Accounts for a period without a valid sensor reading; returns the fault once it persists.
    pub fn sensor_missing(&mut self, config: &JointConfig) -> FaultSet {
        self.invalid_ticks = self.invalid_ticks.saturating_add(1);
        let mut f = FaultSet::EMPTY;
        if self.invalid_ticks as f32 >= config.sensor_invalid_ticks {
            f.insert(Fault::SensorInvalid);
        }
        f
    }

    /// Checks one period's evidence; returns the faults whose conditions now hold long enough.
    pub fn check(&mut self, e: &Evidence, config: &JointConfig, dt: f32) -> FaultSet {
        self.invalid_ticks = 0;
        let mut faults = FaultSet::EMPTY;
        if abs(e.angle) > config.range + config.range_margin {
            faults.insert(Fault::OutOfRange);
        }
        if abs(e.speed) > config.speed_limit * config.overspeed_factor {
            faults.insert(Fault::OverSpeed);
        }
        // Stuck: torque applied but no motion, away from a range end (which also stops the joint),
        // and in Position mode only while the joint has somewhere to go.
        let pushing = abs(e.applied) > config.stuck_torque;
        let still = abs(e.speed) < config.stuck_speed;
        let free_to_move = abs(e.angle) < config.range - config.stuck_error;
        let wants_motion = match e.mode {
            Mode::Position => {
                abs(e.position_error) > config.stuck_error || abs(e.reference_speed) > config.stuck_speed
            }
            Mode::Speed | Mode::Torque => true,
            Mode::Off => false,
        };
        self.stuck_s = if pushing && still && free_to_move && wants_motion { self.stuck_s + dt } else { 0.0 };
        if self.stuck_s >= config.stuck_s {
            faults.insert(Fault::Stuck);
        }
        // Unpowered: torque commanded, but the motor draws far less current than it should.
        let expected = abs(e.applied) / config.torque_constant;
        let commanded = abs(e.applied) > config.unpowered_torque && e.mode != Mode::Off;
        let starved = abs(e.current) < config.unpowered_ratio * expected;
        self.unpowered_s = if commanded && starved { self.unpowered_s + dt } else { 0.0 };
        if self.unpowered_s >= config.unpowered_s {
            faults.insert(Fault::Unpowered);
        }
        faults
    }

    /// Forgets the timers (after faults are cleared).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}
