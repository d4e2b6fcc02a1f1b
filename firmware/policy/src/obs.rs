//! The observation of thesis section 4.5, defined once: which signal, in which order, normalised by
//! which limit. The trainer builds it in float from SI values ([`Layout::observe_si`]); the firmware
//! builds it in Q15 from the robot-bus integers ([`Layout::observe`]). Both divide by the same limit,
//! so the two agree to within one unit of 2^-15 (test).
//!
//! Order: `v_x` of each module (N), `v_y` (N), lateral position `p_y` (N), yaw joint angles (N-1),
//! yaw joint speeds (N-1), yaw torques applied in the previous step (N-1): 6N-3 values. Each is
//! divided by its limit and clamped to [-1, 1]. Changing a limit changes what a trained network
//! means, so it changes the blob format version.

use snake_protocol::limits::THESIS;
use snake_protocol::units::{Meter, MeterPerSec, NewtonMeter, Rad, RadPerSec, Unit};

/// Fewest modules of a snake (one yaw joint).
pub const MIN_MODULES: u8 = 2;
/// Most modules the firmware's buffers are sized for.
pub const MAX_MODULES: u8 = 16;
/// Longest observation: 6 * `MAX_MODULES` - 3.
pub const MAX_OBSERVATION: usize = 6 * MAX_MODULES as usize - 3;
/// Most actions: `MAX_MODULES` - 1.
pub const MAX_ACTIONS: usize = MAX_MODULES as usize - 1;

/// A normalised observation in Q15 (1.0 = 32768, clamped to ±32767), as the network takes it.
pub type Observation = heapless::Vec<i16, MAX_OBSERVATION>;
/// A normalised observation in float, as the trainer's network takes it.
pub type ObservationSi = heapless::Vec<f32, MAX_OBSERVATION>;

/// One kind of value in the observation, in layout order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Module velocity along the commanded direction, m/s; per module.
    VelocityX,
    /// Module velocity across the commanded direction, m/s; per module.
    VelocityY,
    /// Module position across the commanded direction, m; per module.
    LateralPosition,
    /// Yaw joint angle, rad; per joint.
    JointAngle,
    /// Yaw joint speed, rad/s; per joint.
    JointSpeed,
    /// Yaw torque applied in the previous step, N m; per joint.
    PreviousTorque,
}

impl Signal {
    /// Every signal, in layout order.
    pub const ORDER: [Signal; 6] = [
        Signal::VelocityX,
        Signal::VelocityY,
        Signal::LateralPosition,
        Signal::JointAngle,
        Signal::JointSpeed,
        Signal::PreviousTorque,
    ];

    /// Whether there is one per module (else one per joint).
    pub const fn per_module(self) -> bool {
        matches!(self, Signal::VelocityX | Signal::VelocityY | Signal::LateralPosition)
    }

    /// The value that normalises to 1, in robot-bus counts. Joint values use the limits of thesis
    /// table 3.1 (`snake_protocol::limits::THESIS`: ±42.5 deg, 65 deg/s, 6.5 N m), rounded up to
    /// whole counts; the lateral position the 1.5 m termination bound of
    /// section 4.7; the velocities 1 m/s, a margin over the 0.15-0.3 m/s of a crawling snake.
    pub const fn limit_counts(self) -> i16 {
        match self {
            Signal::VelocityX | Signal::VelocityY => 1000,
            Signal::LateralPosition => 1500,
            Signal::JointAngle => THESIS.range_counts(),
            Signal::JointSpeed => THESIS.speed_counts(),
            Signal::PreviousTorque => THESIS.torque_counts(),
        }
    }

    /// Robot-bus counts per SI unit.
    fn per_unit(self) -> f32 {
        match self {
            Signal::VelocityX | Signal::VelocityY => MeterPerSec::PER_UNIT_16,
            Signal::LateralPosition => Meter::PER_UNIT_16,
            Signal::JointAngle => Rad::PER_UNIT_16,
            Signal::JointSpeed => RadPerSec::PER_UNIT_16,
            Signal::PreviousTorque => NewtonMeter::PER_UNIT_16,
        }
    }

    /// The limit in SI units.
    pub fn limit_si(self) -> f32 {
        f32::from(self.limit_counts()) / self.per_unit()
    }

    /// `si / limit`, clamped to [-1, 1]; NaN gives 0.
    pub fn normalize_si(self, si: f32) -> f32 {
        let x = si / self.limit_si();
        if x.is_nan() { 0.0 } else { x.clamp(-1.0, 1.0) }
    }

    /// `counts / limit` in Q15, rounded half away from zero, clamped to ±32767.
    pub fn normalize(self, counts: i16) -> i16 {
        let num = i32::from(counts) << 15;
        let den = i32::from(self.limit_counts());
        let half = if num < 0 { -den / 2 } else { den / 2 };
        ((num + half) / den).clamp(-i32::from(i16::MAX), i32::from(i16::MAX)) as i16
    }
}

/// Refused module count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModulesOutOfRange;

/// The observation and action sizes of an N-module snake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    modules: u8,
}

impl Layout {
    /// The layout for `modules` (`MIN_MODULES..=MAX_MODULES`).
    pub const fn new(modules: u8) -> Result<Self, ModulesOutOfRange> {
        if modules < MIN_MODULES || modules > MAX_MODULES {
            return Err(ModulesOutOfRange);
        }
        Ok(Self { modules })
    }

    /// The layout whose observation is `len` values long, if one is.
    pub const fn for_observation_len(len: usize) -> Option<Self> {
        if len % 6 != 3 || len > 6 * MAX_MODULES as usize {
            return None;
        }
        match Self::new(((len + 3) / 6) as u8) {
            Ok(layout) => Some(layout),
            Err(_) => None,
        }
    }

    /// N.
    pub const fn modules(self) -> u8 {
        self.modules
    }

    /// 6N - 3.
    pub const fn observation_len(self) -> usize {
        6 * self.modules as usize - 3
    }

    /// N - 1.
    pub const fn action_len(self) -> usize {
        self.modules as usize - 1
    }

    /// How many values of `signal` there are.
    pub const fn count(self, signal: Signal) -> usize {
        if signal.per_module() { self.modules as usize } else { self.action_len() }
    }

    /// Every (signal, module or joint index) pair in layout order.
    pub fn entries(self) -> impl Iterator<Item = (Signal, usize)> {
        Signal::ORDER.into_iter().flat_map(move |s| (0..self.count(s)).map(move |i| (s, i)))
    }

    /// The Q15 observation from robot-bus counts: `counts(signal, i)` for module or joint `i`.
    pub fn observe(self, mut counts: impl FnMut(Signal, usize) -> i16) -> Observation {
        self.entries().map(|(s, i)| s.normalize(counts(s, i))).collect()
    }

    /// The float observation from SI values: `si(signal, i)` for module or joint `i`.
    pub fn observe_si(self, mut si: impl FnMut(Signal, usize) -> f32) -> ObservationSi {
        self.entries().map(|(s, i)| s.normalize_si(si(s, i))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn sizes_follow_the_thesis() {
        let nine = Layout::new(9).unwrap();
        assert_eq!((nine.observation_len(), nine.action_len()), (51, 8));
        assert_eq!(nine.entries().count(), 51);
        assert_eq!(Layout::new(MAX_MODULES).unwrap().observation_len(), MAX_OBSERVATION);
        assert_eq!(Layout::new(1), Err(ModulesOutOfRange));
        assert_eq!(Layout::new(MAX_MODULES + 1), Err(ModulesOutOfRange));
    }

    #[test]
    fn order_is_the_thesis_order() {
        let layout = Layout::new(3).unwrap();
        let obs = layout
            .observe(|s, i| s.limit_counts() / 2 * (i as i16 + 1) * if s.per_module() { 1 } else { -1 });
        let q = |x: f64| (x * 32768.0).round() as i16;
        let expected = [q(0.5), q(1.0), 32767, q(0.5), q(1.0), 32767, q(0.5), q(1.0), 32767];
        assert_eq!(&obs[..9], &expected);
        assert_eq!(obs.len(), 15);
        assert!(obs[9..].iter().all(|&v| v < 0));
    }

    #[test]
    fn limits_are_the_joint_limits() {
        assert!((Signal::JointAngle.limit_si() - 42.5f32.to_radians()).abs() < 1e-4);
        assert!((Signal::JointSpeed.limit_si() - 65f32.to_radians()).abs() < 1e-3);
        assert_eq!(Signal::PreviousTorque.limit_si(), 6.5);
        assert_eq!(Signal::VelocityX.normalize_si(f32::NAN), 0.0);
        assert_eq!(Signal::VelocityX.normalize(i16::MIN), -32767);
    }

    proptest! {
        /// The firmware's integers and the trainer's floats see the same observation.
        #[test]
        fn fixed_agrees_with_float(counts in any::<i16>(), k in 0usize..6) {
            let s = Signal::ORDER[k];
            let si = f32::from(counts) / s.per_unit();
            let float = f64::from(s.normalize_si(si)) * 32768.0;
            prop_assert!((f64::from(s.normalize(counts)) - float).abs() <= 1.0);
        }
    }
}
