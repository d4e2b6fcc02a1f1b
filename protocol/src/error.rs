//! Why a frame was refused.

use core::fmt;

/// Why a frame does not decode. Every byte string decodes to a message or to one of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The identifier does not fit in 11 bits.
    IdOutOfRange(u16),
    /// No function has this code.
    UnknownFunction(u8),
    /// A plant-link frame on the robot bus, or the other way round.
    WrongBus,
    /// The node field is not valid for this function.
    BadNode(u8),
    /// The data length is not one this message can have.
    BadLength {
        /// Shortest length the message accepts.
        min: u8,
        /// Longest length the message accepts.
        max: u8,
        /// Length received.
        got: usize,
    },
    /// More data than the frame type can hold.
    TooLong(usize),
    /// A field holds a value outside its enumeration.
    BadValue {
        /// Field name, as in the layout table.
        field: &'static str,
        /// The value found.
        value: u32,
    },
    /// A reserved byte or bit is not zero.
    Reserved,
    /// A float field holds NaN or an infinity.
    NotFinite,
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DecodeError::IdOutOfRange(id) => write!(f, "identifier {id:#x} exceeds 11 bits"),
            DecodeError::UnknownFunction(c) => write!(f, "unknown function code {c}"),
            DecodeError::WrongBus => f.write_str("frame belongs to the other bus"),
            DecodeError::BadNode(n) => write!(f, "node field {n} is not valid here"),
            DecodeError::BadLength { min, max, got } => {
                write!(f, "data length {got} outside {min}..={max}")
            }
            DecodeError::TooLong(n) => write!(f, "{n} data bytes do not fit the frame"),
            DecodeError::BadValue { field, value } => write!(f, "field {field} has bad value {value}"),
            DecodeError::Reserved => f.write_str("reserved bits are not zero"),
            DecodeError::NotFinite => f.write_str("float field is not finite"),
        }
    }
}

impl core::error::Error for DecodeError {}
