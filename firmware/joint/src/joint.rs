//! One joint: mode, shaper, cascaded PID with gain scheduling, notch, limiter and faults.
//!
//! `setpoint -> shaper -> position PID -> speed PID -> notch -> limiter -> motor`. Mode changes are
//! bumpless: the shaper starts from the measured state and the speed loop's integral is preset to the
//! torque being applied. A latched fault turns the joint off until [`Joint::clear_faults`].

use snake_protocol::{Fault, FaultSet, LimitSet, Mode};

use crate::config::JointConfig;
use crate::detect::{Detector, Evidence};
use crate::filter::{Biquad, Differentiator};
use crate::limiter::Limits;
use crate::math::{abs, all_finite, clamp};
use crate::pid::{Gains, Pid};
use crate::schedule::LoopSchedule;
use crate::shaper::{Reference, Shaper};

/// One joint's sensor reading, SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sensor {
    /// Angle, rad.
    pub angle: f32,
    /// Speed, rad/s.
    pub speed: f32,
    /// Motor current, A.
    pub current: f32,
}

/// What a command asks of the joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// No torque.
    Off,
    /// Apply this torque, N m.
    Torque(f32),
    /// Follow this speed, rad/s, with a torque feed-forward.
    Speed {
        /// Target speed, rad/s.
        speed: f32,
        /// Feed-forward torque, N m.
        feedforward: f32,
    },
    /// Go to this angle, rad, through the shaper.
    Position {
        /// Target angle, rad.
        target: f32,
        /// Shaper speed for this move (None: the speed limit).
        speed: Option<f32>,
        /// Feed-forward torque, N m.
        feedforward: f32,
    },
}

/// Why a command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandError {
    /// The joint has a latched fault; clear it first.
    Faulted,
    /// A value is NaN, infinite, or outside the joint's range or limits.
    OutOfRange,
}

/// One period's output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Output {
    /// Motor torque, N m.
    pub torque: f32,
    /// Limiters that acted.
    pub limits: LimitSet,
}

/// A joint controller.
#[derive(Clone, Debug)]
pub struct Joint {
    config: JointConfig,
    dt: f32,
    mode: Mode,
    command: Command,
    shaper: Shaper,
    speed_ref: f32,
    pos_pid: Pid,
    spd_pid: Pid,
    accel: Differentiator,
    notch: Biquad,
    hard: Limits,
    pos_schedule: LoopSchedule,
    spd_schedule: LoopSchedule,
    detector: Detector,
    faults: FaultSet,
    last: Sensor,
    applied: f32,
    limits: LimitSet,
}

impl Joint {
    /// A joint in mode Off, ticking every `dt` seconds. An inconsistent `config` latches
    /// [`Fault::BadParameter`].
    pub fn new(config: JointConfig, dt: f32) -> Self {
        let mut j = Self {
            config,
            dt,
            mode: Mode::Off,
            command: Command::Off,
            shaper: Shaper::at_rest(0.0),
            speed_ref: 0.0,
            pos_pid: Pid::default(),
            spd_pid: Pid::default(),
            accel: Differentiator::new(config.accel_lpf_hz, dt),
            notch: Biquad::IDENTITY,
            hard: config.limits(),
            pos_schedule: config.pos_schedule(),
            spd_schedule: config.spd_schedule(),
            detector: Detector::new(&config, dt),
            faults: FaultSet::EMPTY,
            last: Sensor::default(),
            applied: 0.0,
            limits: LimitSet::EMPTY,
        };
        j.reconfigure(config);
        j
    }

    /// Installs a new configuration (already range-checked by [`JointConfig::set`]).
    pub fn reconfigure(&mut self, config: JointConfig) {
        self.config = config;
        self.hard = config.limits();
        self.pos_schedule = config.pos_schedule();
        self.spd_schedule = config.spd_schedule();
        self.detector.retune(&config, self.dt);
        self.accel = Differentiator::new(config.accel_lpf_hz, self.dt);
        let notch = if config.notch_hz > 0.0 {
            Biquad::notch(config.notch_hz, config.notch_width_hz, 1.0 / self.dt)
        } else {
            Some(Biquad::IDENTITY)
        };
        match notch {
            Some(n) if config.check().is_ok() => {
                self.notch = n;
                self.notch.reset(self.applied);
            }
            _ => self.latch(Fault::BadParameter),
        }
    }

    /// The configuration in force.
    pub fn config(&self) -> &JointConfig {
        &self.config
    }

    /// The control period, s.
    pub fn dt(&self) -> f32 {
        self.dt
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Latched faults.
    pub fn faults(&self) -> FaultSet {
        self.faults
    }

    /// Limiters that acted in the last period.
    pub fn limits(&self) -> LimitSet {
        self.limits
    }

    /// Torque applied in the last period, N m.
    pub fn applied(&self) -> f32 {
        self.applied
    }

    /// The last valid sensor reading.
    pub fn sensor(&self) -> Sensor {
        self.last
    }

    /// The shaper, for settle predictions.
    pub fn shaper(&self) -> &Shaper {
        &self.shaper
    }

    /// Takes a new command. Entering a mode is bumpless; a refused command changes nothing.
    pub fn command(&mut self, command: Command) -> Result<(), CommandError> {
        if !self.faults.is_empty() && command != Command::Off {
            return Err(CommandError::Faulted);
        }
        let c = &self.config;
        let ok = match command {
            Command::Off => true,
            Command::Torque(t) => t.is_finite(),
            Command::Speed { speed, feedforward } => {
                speed.is_finite() && feedforward.is_finite() && speed.abs() <= c.speed_limit
            }
            Command::Position { target, speed, feedforward } => {
                target.is_finite()
                    && target.abs() <= c.range
                    && feedforward.is_finite()
                    && speed.is_none_or(|s| s.is_finite() && s >= 0.0)
            }
        };
        if !ok {
            return Err(CommandError::OutOfRange);
        }
        let mode = match command {
            Command::Off => Mode::Off,
            Command::Torque(_) => Mode::Torque,
            Command::Speed { .. } => Mode::Speed,
            Command::Position { .. } => Mode::Position,
        };
        let entering = mode != self.mode;
        if let Command::Position { target, speed, .. } = command {
            let limits = self.config.shaper(speed);
            // A joint at rest that a load has pushed well towards its new target (a posture's
            // neighbour lifting it) starts the move from where it is: planned from the old
            // reference, it would first be dragged back against that load (docs/joint.md).
            let pushed_ahead = self.shaper.done()
                && abs(self.last.angle - self.shaper.target()) > self.config.stuck_error
                && (target - self.last.angle) * (self.shaper.target() - self.last.angle) < 0.0;
            if entering || pushed_ahead {
                self.shaper = Shaper::plan(self.last.angle, self.last.speed, target, limits);
                // What the position loop integrated against the old reference no longer applies.
                self.pos_pid = Pid::default();
            } else {
                self.shaper.retarget(target, limits);
            }
        }
        if entering {
            self.speed_ref = self.last.speed;
            self.pos_pid = Pid::default();
            self.spd_pid.preset(self.applied, self.config.torque_limit);
        }
        self.mode = mode;
        self.command = command;
        Ok(())
    }

    /// Latches `fault`: torque off until cleared.
    pub fn latch(&mut self, fault: Fault) {
        let mut set = FaultSet::EMPTY;
        set.insert(fault);
        self.latch_all(set);
    }

    /// Latches every fault in `faults` at once (a no-op for none): one test per tick, not one per
    /// kind of fault.
    fn latch_all(&mut self, faults: FaultSet) {
        if !faults.is_empty() {
            self.faults = self.faults.union(faults);
            self.mode = Mode::Off;
            self.command = Command::Off;
        }
    }

    /// Clears latched faults; the joint stays Off until commanded.
    pub fn clear_faults(&mut self) {
        self.faults = FaultSet::EMPTY;
        self.detector.reset();
        if self.config.check().is_err() {
            self.latch(Fault::BadParameter);
        }
    }

    /// One control period with this period's sensor reading (`None`: the encoder gave none).
    pub fn tick(&mut self, sensor: Option<Sensor>) -> Output {
        let dt = self.dt;
        let Some(s) = sensor.filter(|s| all_finite(s.angle, s.speed, s.current)) else {
            let faults = self.detector.sensor_missing();
            self.latch_all(faults);
            return self.finish(0.0, LimitSet::EMPTY);
        };
        self.last = s;
        let accel = self.accel.step(s.speed, dt);
        let mut limits = LimitSet::EMPTY;
        let (torque, position_error, reference_speed) = match self.command {
            Command::Off => (0.0, 0.0, 0.0),
            Command::Torque(t) => (t, 0.0, 0.0),
            Command::Speed { speed, feedforward } => {
                let step =
                    if self.config.accel_limit > 0.0 { self.config.accel_limit * dt } else { f32::INFINITY };
                let previous = self.speed_ref;
                self.speed_ref += clamp(speed - self.speed_ref, -step, step);
                let model = self.model_torque(self.speed_ref, (self.speed_ref - previous) / dt);
                (self.speed_loop(self.speed_ref, s, accel, &mut limits) + model + feedforward, 0.0, 0.0)
            }
            Command::Position { feedforward, .. } => {
                let r = self.shaper.step(dt);
                let speed_cmd = self.position_loop(r, s);
                let model = self.model_torque(r.speed, r.accel);
                let torque = self.speed_loop(speed_cmd, s, accel, &mut limits) + model + feedforward;
                (torque, r.position - s.angle, r.speed)
            }
        };
        let filtered = self.notch.step(torque);
        let limited = self.hard.apply(filtered, s.angle, s.speed);
        limits = limits.union(limited.limits);
        if limited.non_finite {
            self.latch(Fault::NonFinite);
        }
        let evidence = Evidence {
            mode: self.mode,
            angle: s.angle,
            speed: s.speed,
            current: s.current,
            applied: self.applied,
            limited: limited.torque,
            position_error,
            reference_speed,
        };
        let faults = self.detector.check(&evidence);
        self.latch_all(faults);
        let out = if self.mode == Mode::Off { 0.0 } else { limited.torque };
        self.finish(out, limits)
    }

    fn finish(&mut self, torque: f32, limits: LimitSet) -> Output {
        if self.mode == Mode::Off {
            self.notch.reset(0.0);
        }
        let torque = if self.mode == Mode::Off { 0.0 } else { torque };
        self.applied = torque;
        self.limits = limits;
        Output { torque, limits }
    }

    /// Torque the reference needs by the joint model: damping times speed plus inertia times
    /// acceleration, so the loops only correct what the model misses.
    fn model_torque(&self, speed: f32, accel: f32) -> f32 {
        self.config.damping_ff * speed + self.config.inertia_ff * accel
    }

    /// Position loop: the shaped speed plus the scheduled PI correction, within the speed limit.
    fn position_loop(&mut self, r: Reference, s: Sensor) -> f32 {
        let error = r.position - s.angle;
        let (kp, ki) = self.pos_schedule.gains(error);
        let gains = Gains { kp, ki, kd: self.config.pos_kd };
        let correction = self.pos_pid.update(error, s.speed, gains, self.dt, self.config.speed_limit);
        r.speed + correction.value
    }

    /// Speed loop: scheduled PI on the speed error with D on the filtered acceleration.
    // Inlined into both modes' arms: out of line, the call and its spills cost a Cortex-M4 about
    // 19 instructions a tick, 5 % of the tick.
    #[inline(always)]
    fn speed_loop(&mut self, speed_cmd: f32, s: Sensor, accel: f32, limits: &mut LimitSet) -> f32 {
        let max = self.config.speed_limit;
        let cmd = clamp(speed_cmd, -max, max);
        if cmd != speed_cmd {
            limits.insert(snake_protocol::Limit::Speed);
        }
        let error = cmd - s.speed;
        let (kp, ki) = self.spd_schedule.gains(error);
        let gains = Gains { kp, ki, kd: self.config.spd_kd };
        self.spd_pid.update(error, accel, gains, self.dt, self.config.torque_limit).value
    }
}
