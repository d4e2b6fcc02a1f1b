//! A CAN frame: an identifier and up to `CAP` data bytes.

use crate::DecodeError;
use crate::id::CanId;

/// A data frame with room for `CAP` bytes: 8 for classic CAN, 64 for CAN FD.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame<const CAP: usize> {
    id: CanId,
    len: u8,
    data: [u8; CAP],
}

/// A classic CAN 2.0 frame (robot bus).
pub type ClassicFrame = Frame<8>;
/// A CAN FD frame (plant link).
pub type FdFrame = Frame<64>;

/// Data lengths a CAN FD frame can carry (DLC 0..=15).
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

impl<const CAP: usize> Frame<CAP> {
    /// A frame carrying `data`; fails if it holds more than `CAP` bytes.
    pub fn new(id: CanId, data: &[u8]) -> Result<Self, DecodeError> {
        let mut buf = [0; CAP];
        buf.get_mut(..data.len()).ok_or(DecodeError::TooLong(data.len()))?.copy_from_slice(data);
        Ok(Self { id, len: data.len() as u8, data: buf })
    }

    pub(crate) const fn from_parts(id: CanId, len: u8, data: [u8; CAP]) -> Self {
        Self { id, len, data }
    }

    /// The identifier.
    pub fn id(&self) -> CanId {
        self.id
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        self.data.get(..usize::from(self.len)).unwrap_or(&[])
    }

    /// The protocol's frame for any CAN driver's (`embedded_can::Frame`: socketcan's on Linux,
    /// embassy's on the MCU); `None` for an extended identifier or a remote frame, which the
    /// protocol never uses, or data beyond `CAP` bytes.
    pub fn from_can(frame: &impl embedded_can::Frame) -> Option<Self> {
        let embedded_can::Id::Standard(id) = frame.id() else { return None };
        if frame.is_remote_frame() {
            return None;
        }
        Self::new(CanId::from_raw(id.as_raw()).ok()?, frame.data()).ok()
    }

    /// This frame as a CAN driver's; `None` if the driver's type cannot carry its data (more than 8
    /// bytes in a classic frame).
    pub fn to_can<F: embedded_can::Frame>(&self) -> Option<F> {
        F::new(embedded_can::StandardId::new(self.id.raw())?, self.data())
    }
}

impl<const CAP: usize> core::fmt::Debug for Frame<CAP> {
    /// candump's compact form: `123#DEADBEEF`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:03X}#", self.id.raw())?;
        self.data().iter().try_for_each(|b| write!(f, "{b:02X}"))
    }
}
