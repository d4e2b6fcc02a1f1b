//! Small enumerations carried in one byte.

use crate::DecodeError;

/// Defines a `#[repr(u8)]` enum whose decoding names the field on failure.
macro_rules! wire_enum {
    ($(#[$doc:meta])* $name:ident, $field:literal { $($(#[$vdoc:meta])* $variant:ident = $code:literal,)+ }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "kebab-case")]
        #[repr(u8)]
        pub enum $name {
            $($(#[$vdoc])* $variant = $code,)+
        }

        impl $name {
            /// Every variant, in code order.
            pub const ALL: &'static [$name] = &[$($name::$variant,)+];

            /// Every wire code with its variant's name, in code order (the DBC's value tables).
            pub const NAMES: &'static [(i32, &'static str)] = &[$(($code, stringify!($variant)),)+];

            /// The variant with wire code `code`.
            pub fn from_code(code: u8) -> Result<Self, DecodeError> {
                match code {
                    $($code => Ok($name::$variant),)+
                    other => Err(DecodeError::BadValue { field: $field, value: other as u32 }),
                }
            }
        }
    };
}
pub(crate) use wire_enum;

wire_enum!(
    /// A module's two joints.
    Axis, "axis" {
        /// Rotation about the vertical axis: the 2D gait.
        Yaw = 0,
        /// Rotation about the lateral axis: 3D postures.
        Pitch = 1,
    }
);

impl Axis {
    /// Index 0 for yaw, 1 for pitch.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The other axis.
    pub const fn other(self) -> Axis {
        match self {
            Axis::Yaw => Axis::Pitch,
            Axis::Pitch => Axis::Yaw,
        }
    }
}

wire_enum!(
    /// Control mode of one joint.
    Mode, "mode" {
        /// No torque.
        Off = 0,
        /// Torque follows the command (the policy's mode).
        Torque = 1,
        /// Speed loop follows a speed setpoint.
        Speed = 2,
        /// Shaped position setpoint through the cascade (the planner's mode).
        Position = 3,
    }
);

wire_enum!(
    /// Why an emergency stop was sent.
    StopCause, "cause" {
        /// An operator or the brain asked for it.
        Commanded = 1,
        /// The sender has a fault that makes the robot unsafe.
        Fault = 2,
        /// The sender lost contact with a node it depends on.
        Lost = 3,
    }
);

wire_enum!(
    /// Life-cycle state of a node, in its heartbeat.
    NodeState, "state" {
        /// Starting up; not yet accepting commands.
        Boot = 0,
        /// Running; both joints controllable.
        Operational = 1,
        /// Torque off after an emergency stop or watchdog timeout, until cleared.
        Stopped = 2,
        /// At least one joint has a latched fault.
        Faulted = 3,
    }
);

/// A non-empty set of axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AxisMask(u8);

impl AxisMask {
    /// The yaw joint only.
    pub const YAW: Self = Self(1);
    /// The pitch joint only.
    pub const PITCH: Self = Self(2);
    /// Both joints.
    pub const BOTH: Self = Self(3);

    /// The set of the axes flagged (yaw, pitch); `None` when neither is.
    pub const fn of(yaw: bool, pitch: bool) -> Option<Self> {
        match (yaw, pitch) {
            (false, false) => None,
            _ => Some(Self(yaw as u8 | (pitch as u8) << 1)),
        }
    }

    /// Whether `axis` is in the set.
    pub const fn contains(self, axis: Axis) -> bool {
        self.0 & (1 << axis as u8) != 0
    }

    /// Every wire code with the set's name, in code order.
    pub const NAMES: &'static [(i32, &'static str)] = &[(1, "Yaw"), (2, "Pitch"), (3, "Both")];

    /// The bits (bit 0 yaw, bit 1 pitch).
    pub const fn bits(self) -> u8 {
        self.0
    }

    pub(crate) fn from_code(code: u8) -> Result<Self, DecodeError> {
        match code {
            1..=3 => Ok(Self(code)),
            other => Err(DecodeError::BadValue { field: "axes", value: u32::from(other) }),
        }
    }
}
