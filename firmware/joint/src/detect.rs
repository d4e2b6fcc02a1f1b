//! Fault detection for one joint: conditions that must persist for a time before a fault latches.

use snake_protocol::{Fault, FaultSet, Mode};

use crate::config::JointConfig;
use crate::math::abs;

/// The stuck test reads the speed through a low-pass whose time constant is this fraction of the
/// stuck time (1.25 ms for `JointConfig::robot()`): a joint locked with a little play reads a lone
/// speed sample over `stuck_speed` now and then (1.05 times it, once in 180 ms under the shipped policy,
/// docs/faults.md), which would restart the timer. This short a filter bridges such a sample and
/// still starts the timer within a few milliseconds of a joint stopping; a joint that creeps keeps
/// its speed for longer.
const STUCK_SPEED_TAU: f32 = 0.01;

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
    /// Torque the limiter gives for this period, N m.
    pub limited: f32,
    /// Position error in Position mode, rad (0 otherwise).
    pub position_error: f32,
    /// Shaped reference speed in Position mode, rad/s (0 otherwise).
    pub reference_speed: f32,
}

/// The detector's thresholds, derived from the configuration when it is installed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Thresholds {
    /// The period between checks, s.
    dt: f32,
    out_of_range: f32,
    overspeed: f32,
    stuck_torque: f32,
    stuck_speed: f32,
    stuck_error: f32,
    /// Stuck detection stops this far from a range end (which also stops the joint).
    free_angle: f32,
    stuck_s: f32,
    /// Gain per period of the low-pass on the speed the stuck test reads.
    slow_gain: f32,
    /// `stuck_travel` over the period: the reference speeds summed over a push are its travel
    /// over `dt`.
    stuck_travel_per_dt: f32,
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
    /// The measured speed, low-passed.
    slow_speed: f32,
    /// How far the Position-mode reference has moved since the push began, over `dt`.
    reference_travel: f32,
    unpowered_s: f32,
    invalid_ticks: u32,
}

impl Detector {
    /// A detector for `config` checking every `dt` s, with its timers at zero.
    pub fn new(config: &JointConfig, dt: f32) -> Self {
        let at = Thresholds {
            dt,
            out_of_range: config.range + config.range_margin,
            overspeed: config.speed_limit * config.overspeed_factor,
            stuck_torque: config.stuck_torque,
            stuck_speed: config.stuck_speed,
            stuck_error: config.stuck_error,
            free_angle: config.range - config.stuck_error,
            stuck_s: config.stuck_s,
            slow_gain: dt / (STUCK_SPEED_TAU * config.stuck_s + dt),
            stuck_travel_per_dt: config.stuck_travel / dt,
            unpowered_torque: config.unpowered_torque,
            starved_per_nm: config.unpowered_ratio / config.torque_constant,
            unpowered_s: config.unpowered_s,
            sensor_invalid_ticks: config.sensor_invalid_ticks,
        };
        Self { at, ..Self::default() }
    }

    /// Takes `config`'s thresholds; the timers run on (a parameter write mid-run does not restart
    /// them).
    pub fn retune(&mut self, config: &JointConfig, dt: f32) {
        self.at = Self::new(config, dt).at;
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
    pub fn check(&mut self, e: &Evidence) -> FaultSet {
        let at = &self.at;
        let dt = at.dt;
        self.invalid_ticks = 0;
        let mut faults = FaultSet::EMPTY;
        let (angle, speed, applied) = (abs(e.angle), abs(e.speed), abs(e.applied));
        self.slow_speed += (e.speed - self.slow_speed) * at.slow_gain;
        if angle > at.out_of_range {
            faults.insert(Fault::OutOfRange);
        }
        // Over-speed says the drive has lost the speed: only while its torque still drives the
        // motion, in the period that produced this speed and in the governor's answer to it. A
        // joint the world whips (a robot knocked over, a crawling body) while the governor brakes
        // it would lose that braking to the fault's torque off. Judged on the last period's
        // torque alone, a whip from under the governor's zero-torque speed to over the bound in
        // one period latched it: the shipped policy's yaw joints, 7 of 8 in 1,000 s.
        if speed > at.overspeed && driving(e) {
            faults.insert(Fault::OverSpeed);
        }
        // Stuck: torque applied but no motion, away from a range end. In Position mode the push
        // counts only once the joint has somewhere to go: it is behind, or its reference has travelled on without it.
        // A reference that merely creeps (a gait near its turn) leaves a healthy joint in static
        // friction until the error has built the torque to break away.
        let pushing =
            applied > at.stuck_torque && abs(self.slow_speed) < at.stuck_speed && angle < at.free_angle;
        if pushing {
            self.stuck_s += dt;
            self.reference_travel += abs(e.reference_speed);
        } else {
            self.stuck_s = 0.0;
            self.reference_travel = 0.0;
        }
        if self.stuck_s >= at.stuck_s
            && match e.mode {
                Mode::Torque | Mode::Speed => true,
                Mode::Position => {
                    abs(e.position_error) > at.stuck_error || self.reference_travel > at.stuck_travel_per_dt
                }
                // A joint held still, then turned off, is not stuck.
                Mode::Off => false,
            }
        {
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

/// Whether the applied torque pushes with the motion. Out of line and cold: asked only past the
/// over-speed threshold, it costs the tick nothing (the joint tick's budget, docs/joint.md).
#[cold]
#[inline(never)]
fn driving(e: &Evidence) -> bool {
    e.speed * e.applied > 0.0 && e.speed * e.limited > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 0.001;

    /// A joint pushing 4 N m without moving, in `mode`, with this reference speed and error.
    fn push(mode: Mode, reference_speed: f32, position_error: f32) -> Evidence {
        Evidence {
            mode,
            angle: 0.1,
            speed: 0.0,
            current: 8.0,
            applied: 4.0,
            limited: 4.0,
            position_error,
            reference_speed,
        }
    }

    /// The time the detector takes to flag Stuck on `evidence(tick)`, up to a second.
    fn time_to_stuck(evidence: impl Fn(usize) -> Evidence) -> Option<f32> {
        let config = JointConfig::robot();
        let mut d = Detector::new(&config, DT);
        (0..1000).find(|&k| d.check(&evidence(k)).contains(Fault::Stuck)).map(|k| (k + 1) as f32 * DT)
    }

    #[test]
    fn a_locked_joint_is_flagged_in_torque_mode_after_the_stuck_time() {
        let at = time_to_stuck(|_| push(Mode::Torque, 0.0, 0.0)).unwrap();
        assert!((at - JointConfig::robot().stuck_s).abs() < 1.5 * DT, "{at}");
    }

    #[test]
    fn a_lone_speed_sample_from_the_locks_play_does_not_restart_the_timer() {
        // One sample in 50 reads 1.5 times the stuck speed, as a lock with a little play gives
        // (1.05 times, in the SIL run of docs/faults.md).
        let spike = 1.5 * JointConfig::robot().stuck_speed;
        let at = time_to_stuck(|k| Evidence {
            speed: if k % 50 == 25 { spike } else { 0.0 },
            ..push(Mode::Torque, 0.0, 0.0)
        });
        assert!(at.is_some_and(|t| t < JointConfig::robot().stuck_s + 0.01), "{at:?}");
    }

    #[test]
    fn a_joint_that_creeps_is_not_stuck() {
        let creep = 2.0 * JointConfig::robot().stuck_speed;
        assert_eq!(time_to_stuck(|_| Evidence { speed: creep, ..push(Mode::Torque, 0.0, 0.0) }), None);
    }

    #[test]
    fn in_position_mode_a_push_counts_once_the_reference_has_travelled_on() {
        let c = JointConfig::robot();
        // Holding still on target against a load: never stuck.
        assert_eq!(time_to_stuck(|_| push(Mode::Position, 0.0, 0.1 * c.stuck_error)), None);
        // A reference creeping at a tenth of the stuck travel per stuck time: the error builds
        // the torque to break away long before it would count.
        let creep = 0.1 * c.stuck_travel / c.stuck_s;
        assert_eq!(time_to_stuck(|_| push(Mode::Position, creep, 0.1 * c.stuck_error)), None);
        // A reference moving on at 10 deg/s: flagged after the stuck time.
        let at = time_to_stuck(|_| push(Mode::Position, 10f32.to_radians(), 0.1 * c.stuck_error)).unwrap();
        assert!(at < c.stuck_s + 2.0 * DT, "{at}");
        // Held on target for a second, then turned off: not stuck.
        let mut d = Detector::new(&c, DT);
        for _ in 0..1000 {
            assert!(!d.check(&push(Mode::Position, 0.0, 0.0)).contains(Fault::Stuck));
        }
        assert!(!d.check(&push(Mode::Off, 0.0, 0.0)).contains(Fault::Stuck));
        // Behind the reference by more than the stuck error: flagged after the stuck time.
        let at = time_to_stuck(|_| push(Mode::Position, 0.0, 2.0 * c.stuck_error)).unwrap();
        assert!(at < c.stuck_s + 2.0 * DT, "{at}");
    }

    #[test]
    fn over_speed_latches_while_the_drive_pushes_on_not_while_it_brakes() {
        let config = JointConfig::robot();
        let fast = 1.6 * config.speed_limit;
        let spinning =
            |applied, limited| Evidence { speed: -fast, applied, limited, ..push(Mode::Torque, 0.0, 0.0) };
        let over = |e| Detector::new(&config, DT).check(&e).contains(Fault::OverSpeed);
        assert!(over(spinning(-1.0, -1.0)), "pushed that way, and still pushed");
        assert!(!over(spinning(3.0, 3.0)), "braked");
        assert!(!over(spinning(-1.0, 2.0)), "whipped past the bound: the governor brakes it now");
        assert!(!over(spinning(2.0, -1.0)), "braked in the period that made the speed");
        assert!(!over(Evidence { speed: -1.4 * config.speed_limit, ..spinning(-1.0, -1.0) }));
    }
}
