//! The `CanBus` abstraction: send, and receive with a deadline; error frames and bus-off reported
//! as such. Implemented by the in-process hub's ports and by SocketCAN.

use std::time::Duration;

use crate::frame::BusFrame;

/// What a bus can report instead of a frame.
#[derive(Debug)]
pub enum BusError {
    /// The controller saw an error frame (a corrupted transmission); the bus retransmits.
    ErrorFrame,
    /// The controller went bus-off: too many errors; it sends nothing until restarted.
    BusOff,
    /// The frame cannot be carried (an FD length that does not exist).
    BadFrame,
    /// The operating system refused.
    Io(std::io::Error),
}

impl std::fmt::Display for BusError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BusError::ErrorFrame => f.write_str("error frame on the bus"),
            BusError::BusOff => f.write_str("controller is bus-off"),
            BusError::BadFrame => f.write_str("frame length not carried by CAN FD"),
            BusError::Io(e) => write!(f, "bus I/O: {e}"),
        }
    }
}

impl std::error::Error for BusError {}

/// One node's connection to a CAN bus.
pub trait CanBus {
    /// Queues `frame` for transmission.
    fn send(&mut self, frame: &BusFrame) -> Result<(), BusError>;

    /// The next frame from another node, waiting at most `timeout` (virtual time on the
    /// in-process hub, wall time on SocketCAN); `Ok(None)` if none came.
    fn recv(&mut self, timeout: Duration) -> Result<Option<BusFrame>, BusError>;
}
