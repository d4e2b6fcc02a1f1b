//! Scaled integers: the physical quantities on the wire.
//!
//! Real-time robot-bus fields are 16-bit, plant-link fields 32-bit. A value is built from SI units by
//! [`Fixed16::from_si`] (refuses NaN, infinities and out-of-range values) or
//! [`Fixed16::saturating_from_si`] (clamps, and says that it did, so the caller can count it).

use core::fmt;
use core::marker::PhantomData;

/// A physical unit and its two wire resolutions.
pub trait Unit: Copy {
    /// SI symbol, for messages and tables.
    const SYMBOL: &'static str;
    /// Counts per SI unit in a 16-bit robot-bus field.
    const PER_UNIT_16: f32;
    /// Counts per SI unit in a 32-bit plant-link field.
    const PER_UNIT_32: f32;
}

macro_rules! unit {
    ($(#[$doc:meta])* $name:ident, $symbol:literal, $per16:literal, $per32:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub struct $name;
        impl Unit for $name {
            const SYMBOL: &'static str = $symbol;
            const PER_UNIT_16: f32 = $per16;
            const PER_UNIT_32: f32 = $per32;
        }
    };
}

unit!(/** Joint angle: 1e-4 rad (16-bit), 1e-6 rad (32-bit). */ Rad, "rad", 1e4, 1e6);
unit!(/** Joint speed: 1e-3 rad/s (16-bit), 1e-6 rad/s (32-bit). */ RadPerSec, "rad/s", 1e3, 1e6);
unit!(/** Torque: 1e-3 N m (16-bit), 1e-6 N m (32-bit). */ NewtonMeter, "N m", 1e3, 1e6);
unit!(/** Position: 1e-3 m (16-bit), 1e-6 m (32-bit). */ Meter, "m", 1e3, 1e6);
unit!(/** Linear velocity: 1e-3 m/s (16-bit), 1e-6 m/s (32-bit). */ MeterPerSec, "m/s", 1e3, 1e6);
unit!(/** Motor current: 1e-3 A (16-bit), 1e-6 A (32-bit). */ Ampere, "A", 1e3, 1e6);

/// Why a value cannot be put on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RangeError {
    /// NaN or an infinity.
    NotFinite,
    /// Finite, but outside the field's range.
    OutOfRange,
}

impl fmt::Display for RangeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RangeError::NotFinite => f.write_str("value is not finite"),
            RangeError::OutOfRange => f.write_str("value is outside the field's range"),
        }
    }
}

/// The result of a saturating conversion: the value, and whether it had to be clamped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Saturated<T> {
    /// The nearest representable value (zero for NaN).
    pub value: T,
    /// True if the input was NaN or outside the range.
    pub clamped: bool,
}

/// Round half away from zero, the same on every target (no libm).
fn round_to_i64(x: f32) -> i64 {
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    r as i64
}

macro_rules! fixed {
    ($(#[$doc:meta])* $name:ident, $raw:ty, $per:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name<U: Unit> {
            raw: $raw,
            unit: PhantomData<U>,
        }

        impl<U: Unit> $name<U> {
            /// Zero.
            pub const ZERO: Self = Self::from_raw(0);
            /// Largest value.
            pub const MAX: Self = Self::from_raw(<$raw>::MAX);
            /// Smallest value.
            pub const MIN: Self = Self::from_raw(<$raw>::MIN);

            /// The value with wire representation `raw`.
            pub const fn from_raw(raw: $raw) -> Self {
                Self { raw, unit: PhantomData }
            }

            /// The wire representation.
            pub const fn raw(self) -> $raw {
                self.raw
            }

            /// The value in SI units.
            pub fn to_si(self) -> f32 {
                self.raw as f32 / U::$per
            }

            /// The nearest wire value to `si`, refusing NaN, infinities and values out of range.
            pub fn from_si(si: f32) -> Result<Self, RangeError> {
                if !si.is_finite() {
                    return Err(RangeError::NotFinite);
                }
                let counts = round_to_i64(si * U::$per);
                <$raw>::try_from(counts).map(Self::from_raw).map_err(|_| RangeError::OutOfRange)
            }

            /// The nearest wire value to `si`, clamped into range; NaN gives zero.
            pub fn saturating_from_si(si: f32) -> Saturated<Self> {
                match Self::from_si(si) {
                    Ok(value) => Saturated { value, clamped: false },
                    Err(RangeError::NotFinite) if si.is_nan() => {
                        Saturated { value: Self::ZERO, clamped: true }
                    }
                    Err(_) => Saturated {
                        value: if si > 0.0 { Self::MAX } else { Self::MIN },
                        clamped: true,
                    },
                }
            }
        }

        impl<U: Unit> fmt::Debug for $name<U> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{} {}", self.to_si(), U::SYMBOL)
            }
        }
    };
}

fixed!(/** A 16-bit robot-bus quantity in unit `U`. */ Fixed16, i16, PER_UNIT_16);
fixed!(/** A 32-bit plant-link quantity in unit `U`. */ Fixed32, i32, PER_UNIT_32);

/// Joint angle on the robot bus.
pub type Angle = Fixed16<Rad>;
/// Joint speed on the robot bus.
pub type Speed = Fixed16<RadPerSec>;
/// Torque on the robot bus.
pub type Torque = Fixed16<NewtonMeter>;
/// Module position on the robot bus.
pub type Position = Fixed16<Meter>;
/// Module velocity on the robot bus.
pub type Velocity = Fixed16<MeterPerSec>;

/// A roll angle in one byte: a binary angle, 256 counts per turn (1.4 deg), so every byte is a valid
/// angle and the wrap at half a turn is the integer's own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Roll(i8);

impl Roll {
    /// Upright.
    pub const ZERO: Self = Self(0);
    pub(crate) const PER_TURN: f32 = 256.0;

    /// The nearest count to `rad`, any angle (wrapped to a half turn either way); NaN reads as 0.
    pub fn from_si(rad: f32) -> Self {
        if !rad.is_finite() {
            return Self::ZERO;
        }
        let counts = round_to_i64(rad / core::f32::consts::TAU * Self::PER_TURN);
        // Keeping the low byte is the wrap to a half turn either way.
        Self(counts as u8 as i8)
    }

    /// The angle, rad, in [-π, π).
    pub fn to_si(self) -> f32 {
        f32::from(self.0) / Self::PER_TURN * core::f32::consts::TAU
    }

    /// The wire byte.
    pub const fn raw(self) -> i8 {
        self.0
    }

    /// From the wire byte.
    pub const fn from_raw(raw: i8) -> Self {
        Self(raw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn scaling_matches_the_table() {
        assert_eq!(Angle::from_si(0.7418).unwrap().raw(), 7418);
        assert_eq!(Speed::from_si(-1.1345).unwrap().raw(), -1135);
        assert_eq!(Torque::from_si(6.5).unwrap().raw(), 6500);
        assert_eq!(Fixed32::<Rad>::from_si(0.5).unwrap().raw(), 500_000);
        assert_eq!(Angle::from_si(4.0), Err(RangeError::OutOfRange));
        assert_eq!(Angle::from_si(f32::NAN), Err(RangeError::NotFinite));
    }

    #[test]
    fn roll_wraps_at_half_a_turn() {
        assert_eq!(Roll::from_si(core::f32::consts::FRAC_PI_2).raw(), 64);
        assert_eq!(Roll::from_si(-core::f32::consts::FRAC_PI_2).raw(), -64);
        assert_eq!(Roll::from_si(core::f32::consts::PI).raw(), -128);
        assert_eq!(Roll::from_si(3.0 * core::f32::consts::PI).raw(), -128);
        assert_eq!(Roll::from_si(f32::NAN), Roll::ZERO);
        assert!((Roll::from_raw(64).to_si() - core::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn saturation_is_reported() {
        let s = Torque::saturating_from_si(1e9);
        assert_eq!(s, Saturated { value: Torque::MAX, clamped: true });
        let s = Torque::saturating_from_si(f32::NEG_INFINITY);
        assert_eq!(s, Saturated { value: Torque::MIN, clamped: true });
        let s = Torque::saturating_from_si(f32::NAN);
        assert_eq!(s, Saturated { value: Torque::ZERO, clamped: true });
        assert!(!Torque::saturating_from_si(1.0).clamped);
    }

    proptest! {
        #[test]
        fn raw_round_trips_through_si(raw in any::<i16>()) {
            let a = Angle::from_raw(raw);
            prop_assert_eq!(Angle::from_si(a.to_si()), Ok(a));
        }

        #[test]
        fn conversion_error_is_at_most_half_a_count(x in -3.2f32..3.2) {
            let a = Angle::from_si(x).unwrap();
            prop_assert!((a.to_si() - x).abs() <= 0.5e-4 + 1e-6);
        }
    }
}
