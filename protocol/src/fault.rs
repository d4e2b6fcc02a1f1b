//! Joint fault and limiting flags, as they travel in joint-state and fault frames.
//!
//! Faults latch: once raised they stay set, with torque off for the faulted joint, until a
//! [`Command::ClearFaults`](crate::Command::ClearFaults). Limiting flags are not faults: they say that
//! a limiter is active in this control period, and clear themselves. `docs/faults.md` gives each
//! flag's cause, reaction and clearing.

use serde::{Deserialize, Serialize};

/// One fault. The number is its bit in [`FaultSet`] and never changes meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Fault {
    /// Torque above the stuck threshold for the stuck time without motion.
    Stuck = 0,
    /// Torque commanded, but the motor current stays near zero or the motion contradicts it.
    Unpowered = 1,
    /// The angle left the range by more than the range margin.
    OutOfRange = 2,
    /// The speed exceeded the speed limit by more than the speed margin.
    OverSpeed = 3,
    /// The encoder reported an invalid reading, or none arrived.
    SensorInvalid = 4,
    /// No valid command for the watchdog period while enabled.
    CommandTimeout = 5,
    /// A parameter set is inconsistent (for example a minimum gain above its maximum).
    BadParameter = 6,
    /// Bus errors above the tolerated rate.
    BusError = 7,
    /// A command or computation produced NaN or an infinity.
    NonFinite = 8,
    /// An emergency stop was received.
    EmergencyStop = 9,
}

impl Fault {
    /// Every fault, in bit order.
    pub const ALL: [Fault; 10] = [
        Fault::Stuck,
        Fault::Unpowered,
        Fault::OutOfRange,
        Fault::OverSpeed,
        Fault::SensorInvalid,
        Fault::CommandTimeout,
        Fault::BadParameter,
        Fault::BusError,
        Fault::NonFinite,
        Fault::EmergencyStop,
    ];

    /// The flag's name, as the DBC's signal and `snake decode --json` call it.
    pub const fn name(self) -> &'static str {
        match self {
            Fault::Stuck => "stuck",
            Fault::Unpowered => "unpowered",
            Fault::OutOfRange => "out_of_range",
            Fault::OverSpeed => "over_speed",
            Fault::SensorInvalid => "sensor_invalid",
            Fault::CommandTimeout => "command_timeout",
            Fault::BadParameter => "bad_parameter",
            Fault::BusError => "bus_error",
            Fault::NonFinite => "non_finite",
            Fault::EmergencyStop => "emergency_stop",
        }
    }
}

/// A set of latched faults (bits 0..=11 of the flags word).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FaultSet(u16);

impl FromIterator<Fault> for FaultSet {
    fn from_iter<I: IntoIterator<Item = Fault>>(faults: I) -> Self {
        let mut set = Self::EMPTY;
        faults.into_iter().for_each(|f| set.insert(f));
        set
    }
}

impl FaultSet {
    /// No fault.
    pub const EMPTY: Self = Self(0);
    pub(crate) const MASK: u16 = (1 << 12) - 1;

    /// The set whose bits are `bits`; `None` if a bit outside 0..=11 or an unassigned bit is set.
    pub fn from_bits(bits: u16) -> Option<Self> {
        let known = Fault::ALL.iter().fold(0u16, |acc, f| acc | 1 << *f as u8);
        (bits & !known == 0).then_some(Self(bits))
    }

    /// The bits.
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// Adds `fault`.
    pub fn insert(&mut self, fault: Fault) {
        self.0 |= 1 << fault as u8;
    }

    /// Whether `fault` is set.
    pub const fn contains(self, fault: Fault) -> bool {
        self.0 & (1 << fault as u8) != 0
    }

    /// Whether no fault is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The faults in either set.
    pub const fn union(self, other: FaultSet) -> FaultSet {
        FaultSet(self.0 | other.0)
    }

    /// The faults in `self` that are not in `older`.
    pub const fn since(self, older: FaultSet) -> FaultSet {
        FaultSet(self.0 & !older.0)
    }

    /// Iterates over the faults that are set.
    pub fn iter(self) -> impl Iterator<Item = Fault> {
        Fault::ALL.into_iter().filter(move |f| self.contains(*f))
    }
}

/// A limiter that is active this control period. The number is its bit in [`LimitSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Limit {
    /// The torque command was clamped to the torque limit.
    Torque = 0,
    /// The speed command was clamped to the speed limit.
    Speed = 1,
    /// Torque is tapered near a range end.
    Range = 2,
}

impl Limit {
    /// Every limiter, in bit order.
    pub const ALL: [Limit; 3] = [Limit::Torque, Limit::Speed, Limit::Range];

    /// The flag's name, as the DBC's signal and `snake decode --json` call it.
    pub const fn name(self) -> &'static str {
        match self {
            Limit::Torque => "torque_limited",
            Limit::Speed => "speed_limited",
            Limit::Range => "range_limited",
        }
    }
}

/// Active limiters (bits 12..=14 of the flags word).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LimitSet(u8);

impl LimitSet {
    /// No limiter active.
    pub const EMPTY: Self = Self(0);
    const KNOWN: u8 = 0b111;

    /// The set whose bits are `bits`, `None` if an unassigned bit is set.
    pub fn from_bits(bits: u8) -> Option<Self> {
        (bits & !Self::KNOWN == 0).then_some(Self(bits))
    }

    /// The bits.
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// Adds `limit`.
    pub fn insert(&mut self, limit: Limit) {
        self.0 |= 1 << limit as u8;
    }

    /// Whether `limit` is set.
    pub const fn contains(self, limit: Limit) -> bool {
        self.0 & (1 << limit as u8) != 0
    }

    /// The limiters in either set.
    pub const fn union(self, other: LimitSet) -> LimitSet {
        LimitSet(self.0 | other.0)
    }
}

/// The 16-bit flags word of a joint-state frame: faults low, limiting high, bit 15 reserved.
pub(crate) fn pack_flags(faults: FaultSet, limits: LimitSet) -> u16 {
    faults.bits() | u16::from(limits.bits()) << 12
}

pub(crate) fn unpack_flags(word: u16) -> Option<(FaultSet, LimitSet)> {
    let faults = FaultSet::from_bits(word & FaultSet::MASK)?;
    let limits = LimitSet::from_bits((word >> 12) as u8)?;
    Some((faults, limits))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_track_faults() {
        let mut s = FaultSet::EMPTY;
        s.insert(Fault::Stuck);
        s.insert(Fault::CommandTimeout);
        assert_eq!(s.bits(), 0b10_0001);
        assert!(s.contains(Fault::Stuck) && !s.contains(Fault::Unpowered));
        let mut newer = s;
        newer.insert(Fault::OverSpeed);
        assert_eq!(newer.since(s).iter().collect::<heapless::Vec<_, 4>>(), [Fault::OverSpeed]);
        assert_eq!(FaultSet::from_bits(1 << 10), None);
        assert_eq!([Fault::CommandTimeout, Fault::Stuck, Fault::Stuck].into_iter().collect::<FaultSet>(), s);
    }

    #[test]
    fn flags_word_round_trips() {
        let mut f = FaultSet::EMPTY;
        f.insert(Fault::EmergencyStop);
        let mut l = LimitSet::EMPTY;
        l.insert(Limit::Range);
        let w = pack_flags(f, l);
        assert_eq!(w, 1 << 9 | 1 << 14);
        assert_eq!(unpack_flags(w), Some((f, l)));
        assert_eq!(unpack_flags(1 << 15), None);
    }
}
