//! A frame on either bus: a classic CAN 2.0 frame (robot bus) or a CAN FD frame (plant link).

use snake_protocol::busload::{frame_bits, worst_case_bits};
use snake_protocol::{CanId, ClassicFrame, FD_LENGTHS, FdFrame};

/// A frame as the buses carry it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusFrame {
    /// Classic CAN, up to 8 bytes.
    Classic(ClassicFrame),
    /// CAN FD, up to 64 bytes.
    Fd(FdFrame),
}

impl BusFrame {
    /// The identifier.
    pub fn id(&self) -> CanId {
        match self {
            BusFrame::Classic(f) => f.id(),
            BusFrame::Fd(f) => f.id(),
        }
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        match self {
            BusFrame::Classic(f) => f.data(),
            BusFrame::Fd(f) => f.data(),
        }
    }

    /// Bit times on the bus: exact stuffing for a classic frame; for an FD frame the classic
    /// worst case for its length (the plant link is virtual wiring, so this only orders it).
    pub fn bits(&self) -> u32 {
        match self {
            BusFrame::Classic(f) => frame_bits(f),
            BusFrame::Fd(f) => worst_case_bits(f.data().len()),
        }
    }

    /// Whether an FD frame's length is one CAN FD can carry.
    pub fn is_valid(&self) -> bool {
        match self {
            BusFrame::Classic(_) => true,
            BusFrame::Fd(f) => FD_LENGTHS.contains(&f.data().len()),
        }
    }
}

impl From<ClassicFrame> for BusFrame {
    fn from(f: ClassicFrame) -> Self {
        BusFrame::Classic(f)
    }
}

impl From<FdFrame> for BusFrame {
    fn from(f: FdFrame) -> Self {
        BusFrame::Fd(f)
    }
}
