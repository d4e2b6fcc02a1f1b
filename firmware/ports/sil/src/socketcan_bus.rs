//! [`CanBus`] over Linux SocketCAN: any interface (`vcan0`, `can0`), classic and FD frames on one
//! CAN_RAW socket with FD enabled, error frames reported as [`BusError`].

use std::io;
use std::time::Duration;

use snake_protocol::{ClassicFrame, FdFrame};
use socketcan::{CanAnyFrame, CanFdSocket, Socket, SocketOptions};

use crate::bus::{BusError, CanBus};
use crate::frame::BusFrame;

/// `CAN_ERR_BUSOFF` in an error frame's identifier (linux/can/error.h).
const CAN_ERR_BUSOFF: u32 = 0x0000_0040;

/// A node's socket on one SocketCAN interface.
#[derive(Debug)]
pub struct SocketCanBus {
    socket: CanFdSocket,
}

impl SocketCanBus {
    /// Opens `iface` for classic and FD frames, with error frames delivered.
    pub fn open(iface: &str) -> Result<Self, BusError> {
        let socket = CanFdSocket::open(iface).map_err(BusError::Io)?;
        socket.set_error_filter_accept_all().map_err(BusError::Io)?;
        Ok(Self { socket })
    }

    /// Receives only frames whose identifier matches `id` on the bits of `mask` (a kernel filter).
    pub fn set_filter(&self, id: u16, mask: u16) -> Result<(), BusError> {
        let filter = socketcan::CanFilter::new(u32::from(id), u32::from(mask));
        self.socket.set_filters(&[filter]).map_err(BusError::Io)
    }
}

impl CanBus for SocketCanBus {
    fn send(&mut self, frame: &BusFrame) -> Result<(), BusError> {
        let any = match frame {
            BusFrame::Classic(f) => f.to_can().map(CanAnyFrame::Normal),
            BusFrame::Fd(f) => f.to_can().map(CanAnyFrame::Fd),
        }
        .ok_or(BusError::BadFrame)?;
        self.socket.write_frame(&any).map_err(BusError::Io)
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<BusFrame>, BusError> {
        let frame = match self.socket.read_frame_timeout(timeout.max(Duration::from_micros(1))) {
            Ok(f) => f,
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut) => {
                return Ok(None);
            }
            Err(e) => return Err(BusError::Io(e)),
        };
        match frame {
            // Extended (29-bit) identifiers are not this protocol's: they are ignored.
            CanAnyFrame::Normal(f) => Ok(ClassicFrame::from_can(&f).map(BusFrame::Classic)),
            CanAnyFrame::Fd(f) => Ok(FdFrame::from_can(&f).map(BusFrame::Fd)),
            CanAnyFrame::Error(e) if e.error_bits() & CAN_ERR_BUSOFF != 0 => Err(BusError::BusOff),
            CanAnyFrame::Error(_) => Err(BusError::ErrorFrame),
            _ => Ok(None),
        }
    }
}
