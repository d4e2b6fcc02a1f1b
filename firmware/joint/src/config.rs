//! The joint's parameters: one table gives each its bus id, unit, range and default, and the
//! consistency rules say which combinations are refused. The table is the register map of the
//! `ParamRequest` frames (`docs/joint.md` lists it).

use snake_protocol::ParamId;
use snake_protocol::limits::THESIS;

use crate::limiter::Limits;
use crate::schedule::LoopSchedule;
use crate::shaper::ShaperLimits;

/// Why a parameter write was refused; the old value is kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamError {
    /// No parameter has this id.
    Unknown,
    /// Outside the parameter's range (or not finite).
    OutOfRange,
    /// In range, but inconsistent with the other parameters.
    Inconsistent,
    /// A write with no configuration session open (docs/security.md).
    Unauthorized,
}

macro_rules! params {
    ($($(#[$doc:meta])* $id:literal $field:ident $konst:ident : $unit:literal, $min:expr, $max:expr, $default:expr;)+) => {
        /// Every parameter's bus id, by name: what the brain and the hosts address a joint's
        /// parameters with, checked by the compiler instead of looked up by string.
        pub mod param {
            use snake_protocol::ParamId;
            $($(#[$doc])* pub const $konst: ParamId = ParamId($id);)+
        }

        /// Every parameter of one joint, in SI units.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct JointConfig {
            $($(#[$doc])* pub $field: f32,)+
        }

        impl Default for JointConfig {
            fn default() -> Self {
                Self { $($field: $default,)+ }
            }
        }

        /// A parameter's entry in the table.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ParamInfo {
            /// Bus id.
            pub id: ParamId,
            /// Field name.
            pub name: &'static str,
            /// SI unit.
            pub unit: &'static str,
            /// Smallest accepted value.
            pub min: f32,
            /// Largest accepted value.
            pub max: f32,
            /// Value at boot.
            pub default: f32,
        }

        /// The table, in id order.
        pub const PARAMS: &[ParamInfo] = &[
            $(ParamInfo { id: ParamId($id), name: stringify!($field), unit: $unit, min: $min, max: $max, default: $default },)+
        ];

        impl JointConfig {
            /// The value of parameter `id`.
            pub fn get(&self, id: ParamId) -> Result<f32, ParamError> {
                match id.0 {
                    $($id => Ok(self.$field),)+
                    _ => Err(ParamError::Unknown),
                }
            }

            fn slot(&mut self, id: ParamId) -> Option<&mut f32> {
                match id.0 {
                    $($id => Some(&mut self.$field),)+
                    _ => None,
                }
            }
        }
    };
}

params! {
    /// Largest motor torque: 6.5 N m (thesis table 3.1, `snake_protocol::limits`).
    0 torque_limit TORQUE_LIMIT: "N m", 0.0, 10.0, THESIS.torque;
    /// Largest joint speed: 65 deg/s (table 3.1).
    1 speed_limit SPEED_LIMIT: "rad/s", 0.01, 3.0, THESIS.speed();
    /// Range end: ±42.5 deg (table 3.1).
    2 range RANGE: "rad", 0.01, 1.5, THESIS.range();
    /// Deceleration the soft range limit plans with: the joint brakes to stop at the range end.
    3 range_decel RANGE_DECEL: "rad/s^2", 0.1, 1000.0, 20.0;
    /// Shaper acceleration; 0 turns the shaper off (setpoints step).
    4 accel_limit ACCEL_LIMIT: "rad/s^2", 0.0, 200.0, 4.0;
    /// Position loop P gain at large error (eq. 5.1 Gmin).
    5 pos_kp_min POS_KP_MIN: "1/s", 0.0, 200.0, 10.0;
    /// Position loop P gain at zero error (eq. 5.1 Gmax).
    6 pos_kp_max POS_KP_MAX: "1/s", 0.0, 200.0, 20.0;
    /// Position loop I gain at large error.
    7 pos_ki_min POS_KI_MIN: "1/s^2", 0.0, 500.0, 0.0;
    /// Position loop I gain at zero error.
    8 pos_ki_max POS_KI_MAX: "1/s^2", 0.0, 500.0, 10.0;
    /// Position schedule sensitivity K.
    9 pos_sched_k POS_SCHED_K: "1/rad", 0.0, 1000.0, 20.0;
    /// Position schedule saturation c.
    10 pos_sched_c POS_SCHED_C: "", 0.0, 20.0, 2.0;
    /// Position loop D gain on the measured speed (small, unscheduled).
    11 pos_kd POS_KD: "", 0.0, 1.0, 0.0;
    /// Speed loop P gain at large error.
    12 spd_kp_min SPD_KP_MIN: "N m s/rad", 0.0, 50.0, 2.0;
    /// Speed loop P gain at zero error.
    13 spd_kp_max SPD_KP_MAX: "N m s/rad", 0.0, 50.0, 4.0;
    /// Speed loop I gain at large error.
    14 spd_ki_min SPD_KI_MIN: "N m/rad", 0.0, 500.0, 10.0;
    /// Speed loop I gain at zero error.
    15 spd_ki_max SPD_KI_MAX: "N m/rad", 0.0, 500.0, 40.0;
    /// Speed schedule sensitivity K.
    16 spd_sched_k SPD_SCHED_K: "s/rad", 0.0, 1000.0, 4.0;
    /// Speed schedule saturation c.
    17 spd_sched_c SPD_SCHED_C: "", 0.0, 20.0, 2.0;
    /// Speed loop D gain on the filtered acceleration (small, unscheduled).
    18 spd_kd SPD_KD: "N m s^2/rad", 0.0, 1.0, 0.002;
    /// Cutoff of the low-pass on the differentiated speed.
    19 accel_lpf_hz ACCEL_LPF_HZ: "Hz", 1.0, 1000.0, 30.0;
    /// Notch centre frequency; 0 turns the notch off.
    20 notch_hz NOTCH_HZ: "Hz", 0.0, 5000.0, 0.0;
    /// Notch -3 dB bandwidth.
    21 notch_width_hz NOTCH_WIDTH_HZ: "Hz", 0.1, 5000.0, 10.0;
    /// Command watchdog: no valid command for this long while enabled turns torque off; 0 = off.
    22 watchdog_s WATCHDOG_S: "s", 0.0, 10.0, 0.03;
    /// Stuck detection: torque above this, with the joint slower than `stuck_speed` ...
    23 stuck_torque STUCK_TORQUE: "N m", 0.0, 10.0, 1.0;
    /// ... and, in Position mode, the reference travelling more than this during the push ...
    24 stuck_travel STUCK_TRAVEL: "rad", 0.0, 0.2, 0.5 * DEG;
    /// ... or the Position-mode error above this ...
    25 stuck_error STUCK_ERROR: "rad", 0.0, 1.0, 2.0 * DEG;
    /// ... for this long.
    26 stuck_s STUCK_S: "s", 0.001, 5.0, 0.04;
    /// Unpowered detection: commanded torque above this ...
    27 unpowered_torque UNPOWERED_TORQUE: "N m", 0.0, 10.0, 0.5;
    /// ... with current below this fraction of the expected current ...
    28 unpowered_ratio UNPOWERED_RATIO: "", 0.0, 1.0, 0.2;
    /// ... for this long.
    29 unpowered_s UNPOWERED_S: "s", 0.001, 5.0, 0.04;
    /// Motor torque constant, for the expected current.
    30 torque_constant TORQUE_CONSTANT: "N m/A", 0.001, 100.0, 0.5;
    /// Over-speed fault above this multiple of the speed limit.
    31 overspeed_factor OVERSPEED_FACTOR: "", 1.0, 10.0, 1.5;
    /// Out-of-range fault this far beyond the range end.
    32 range_margin RANGE_MARGIN: "rad", 0.0, 0.5, 3.0 * DEG;
    /// Consecutive invalid sensor readings that raise a sensor fault.
    33 sensor_invalid_ticks SENSOR_INVALID_TICKS: "", 1.0, 1000.0, 3.0;
    /// Feed-forward of the shaped speed: the joint's own viscous damping (thesis table 3.2).
    34 damping_ff DAMPING_FF: "N m s/rad", 0.0, 20.0, 1.1;
    /// Feed-forward of the shaped acceleration: the inertia the joint moves (posture dependent).
    35 inertia_ff INERTIA_FF: "kg m^2", 0.0, 10.0, 0.0;
    /// Gain of the limiter's speed governor: the torque available falls by this much per rad/s
    /// of speed towards the ceiling (like a motor's torque-speed line). Keep it below J/dt for a
    /// smooth limit: the default suits J >= 0.05 kg m² at 200 Hz.
    36 governor_gain GOVERNOR_GAIN: "N m s/rad", 0.1, 1000.0, 10.0;
    /// Stuck detection: the measured speed below which the joint counts as not moving.
    37 stuck_speed STUCK_SPEED: "rad/s", 0.0, 1.0, 0.02;
}

const DEG: f32 = core::f32::consts::PI / 180.0;

/// Fraction of the speed limit the shaper plans with.
pub const SHAPER_SPEED_FRACTION: f32 = 0.9;

impl JointConfig {
    /// Writes parameter `id`, keeping the old value unless the new one is in range and consistent.
    pub fn set(&mut self, id: ParamId, value: f32) -> Result<(), ParamError> {
        let info = PARAMS.iter().find(|p| p.id == id).ok_or(ParamError::Unknown)?;
        if !(value.is_finite() && value >= info.min && value <= info.max) {
            return Err(ParamError::OutOfRange);
        }
        let mut next = *self;
        *next.slot(id).ok_or(ParamError::Unknown)? = value;
        next.check()?;
        *self = next;
        Ok(())
    }

    /// Checks that every parameter is within its table range (so finite) and the rules that tie
    /// parameters together. The loops and the limiter rely on it and do not test their
    /// parameters again on every tick.
    pub fn check(&self) -> Result<(), ParamError> {
        let in_range = PARAMS.iter().all(|p| self.get(p.id).is_ok_and(|v| v >= p.min && v <= p.max));
        if !in_range {
            return Err(ParamError::OutOfRange);
        }
        let ordered = self.pos_kp_min <= self.pos_kp_max
            && self.pos_ki_min <= self.pos_ki_max
            && self.spd_kp_min <= self.spd_kp_max
            && self.spd_ki_min <= self.spd_ki_max;
        if ordered { Ok(()) } else { Err(ParamError::Inconsistent) }
    }

    /// The joints' parameters for the robot, found by measurement in the loop (`docs/sil.md`); the
    /// SIL runs and the RL environment both use it. The firmware defaults, with eq. 5.1's gain
    /// schedule on for the position loop (K 20 /rad, c 2) and the speed loop's I (K 4 s/rad, c 2),
    /// the over-speed fault at the defaults' 1.5 times the speed limit and the notch off, except:
    /// - the speed loop's P fixed at 4 N m s/rad: scheduled down to 2 at large errors, it let the
    ///   yaw joints of a robot knocked onto its side, which then hold the body up, fall at
    ///   78 deg/s while they straightened, and the pitch joints drag behind the gait there;
    /// - the limiter's speed governor at gain 6 rather than 10: at rest it allows `gain` times the
    ///   speed limit, 6.8 N m, just over the torque limit, so a stalled joint still gets its full
    ///   torque (at gain 4 it got 4.5 N m), while the governor stays gentle on the light load of
    ///   two links held sideways by friction (docs/sim.md, Armature);
    /// - the stuck fault at 2 N m (under a third of the torque limit) held for 125 ms: at 100 ms,
    ///   healthy joints of 11 modules on wheels, at their torque limit while the gait starts, were
    ///   flagged (docs/faults.md).
    ///
    /// The notch stays off: the torques' spectrum in the loop shows no resonance, only a 0.027 N m
    /// ripple at the loop's own Nyquist rate, where no notch can sit (docs/joint.md).
    pub fn robot() -> Self {
        Self {
            spd_kp_min: 4.0,
            governor_gain: 6.0,
            stuck_torque: 2.0,
            stuck_s: 0.125,
            ..JointConfig::default()
        }
    }

    /// Whether the notch fits the sampling rate `sample_hz`.
    pub fn notch_fits(&self, sample_hz: f32) -> bool {
        self.notch_hz == 0.0 || self.notch_hz < 0.5 * sample_hz
    }

    /// The hard limits.
    pub fn limits(&self) -> Limits {
        Limits {
            torque: self.torque_limit,
            speed: self.speed_limit,
            range: self.range,
            range_decel: self.range_decel,
            gain: self.governor_gain,
            damping: self.damping_ff,
        }
    }

    /// The shaper limits, with an optional lower speed for one command. The shaper plans at most
    /// [`SHAPER_SPEED_FRACTION`] of the speed limit, leaving the loops headroom to correct errors
    /// below the limiter's speed taper.
    pub fn shaper(&self, speed: Option<f32>) -> ShaperLimits {
        let ceiling = SHAPER_SPEED_FRACTION * self.speed_limit;
        let speed = speed.filter(|s| *s > 0.0).map_or(ceiling, |s| s.min(ceiling));
        ShaperLimits { speed, accel: self.accel_limit }
    }

    /// The position loop's P and I schedules (eq. 5.1).
    pub fn pos_schedule(&self) -> LoopSchedule {
        LoopSchedule::new(
            self.pos_sched_k,
            self.pos_sched_c,
            (self.pos_kp_min, self.pos_kp_max),
            (self.pos_ki_min, self.pos_ki_max),
        )
    }

    /// The speed loop's P and I schedules (eq. 5.1).
    pub fn spd_schedule(&self) -> LoopSchedule {
        LoopSchedule::new(
            self.spd_sched_k,
            self.spd_sched_c,
            (self.spd_kp_min, self.spd_kp_max),
            (self.spd_ki_min, self.spd_ki_max),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_in_range_and_consistent() {
        let c = JointConfig::default();
        c.check().unwrap();
        for p in PARAMS {
            let v = c.get(p.id).unwrap();
            assert!(v >= p.min && v <= p.max, "{} = {v}", p.name);
            assert_eq!(v, p.default);
        }
        let mut ids: Vec<u8> = PARAMS.iter().map(|p| p.id.0).collect();
        ids.dedup();
        assert_eq!(ids.len(), PARAMS.len());
    }

    #[test]
    fn docs_list_every_parameter() {
        let doc = include_str!("../../../docs/joint.md");
        for p in PARAMS {
            let row = format!("| {} | `{}` | {} |", p.id.0, p.name, p.unit);
            assert!(doc.contains(&row), "docs/joint.md lacks the row of {}", p.name);
        }
    }

    #[test]
    fn refused_writes_keep_the_old_value() {
        let mut c = JointConfig::default();
        assert_eq!(c.set(ParamId(0), 11.0), Err(ParamError::OutOfRange));
        assert_eq!(c.set(ParamId(0), f32::NAN), Err(ParamError::OutOfRange));
        assert_eq!(c.set(ParamId(5), 100.0), Err(ParamError::Inconsistent));
        assert_eq!(c.set(ParamId(250), 1.0), Err(ParamError::Unknown));
        assert_eq!(c, JointConfig::default());
        c.set(ParamId(0), 3.0).unwrap();
        assert_eq!(c.torque_limit, 3.0);
        // A configuration built by hand is checked as a whole.
        let nan = JointConfig { governor_gain: f32::NAN, ..JointConfig::default() };
        assert_eq!(nan.check(), Err(ParamError::OutOfRange));
        let negative = JointConfig { speed_limit: -1.0, ..JointConfig::default() };
        assert_eq!(negative.check(), Err(ParamError::OutOfRange));
        assert_eq!(c.torque_limit, 3.0);
    }
}
