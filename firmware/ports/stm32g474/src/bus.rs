//! The robot bus on FDCAN1: CAN 2.0 classic frames at 1 Mbit/s, PA11 RX and PA12 TX to a 3.3 V
//! transceiver; frames converted between embassy's type and the protocol's.

use embassy_futures::select::{Either, select};
use embassy_stm32::can::{self, CanConfigurator, CanRx, CanTx, Frame, OperatingMode};
use embassy_stm32::peripherals::{FDCAN1, PA11, PA12};
use embassy_stm32::{Peri, bind_interrupts};
use embassy_time::{Duration, Ticker, with_timeout};
use snake_protocol::ClassicFrame;

/// Robot-bus bit rate (DESIGN section 4).
pub const BITRATE: u32 = 1_000_000;

bind_interrupts!(
    /// FDCAN1's two interrupt lines, serviced by embassy's driver.
    pub struct Irqs {
        FDCAN1_IT0 => can::IT0InterruptHandler<FDCAN1>;
        FDCAN1_IT1 => can::IT1InterruptHandler<FDCAN1>;
    }
);

/// FDCAN1 at [`BITRATE`] in normal mode, every standard frame accepted (the firmware filters by
/// id itself, as on every other bus), split into a [`Sender`] waiting at most `wait` for a mailbox
/// and the receiver.
pub fn start(
    fdcan: Peri<'static, FDCAN1>,
    rx: Peri<'static, PA11>,
    tx: Peri<'static, PA12>,
    wait: Duration,
) -> (Sender, CanRx<'static>) {
    let mut config = CanConfigurator::new(fdcan, rx, tx, Irqs);
    config.set_bitrate(BITRATE);
    let (tx, rx, _) = config.start(OperatingMode::NormalOperationMode).split();
    (Sender { tx, wait, dropped: 0 }, rx)
}

/// The transmit half, which never stalls the control loop on a bus nobody acknowledges: a frame
/// that finds no mailbox within the wait is dropped and counted (the watchdog guards the loop; a
/// joint's command timeout and the brain's lost-node count deal with a silent bus).
pub struct Sender {
    tx: CanTx<'static>,
    wait: Duration,
    dropped: u32,
}

impl Sender {
    /// Sends the frames `next` gives until it gives none.
    pub async fn flush(&mut self, mut next: impl FnMut() -> Option<ClassicFrame>) {
        let before = self.dropped;
        while let Some(frame) = next() {
            let sent = match to_wire(&frame) {
                // `Some` is a lower-priority frame the new one displaced from its mailbox.
                Some(f) => matches!(with_timeout(self.wait, self.tx.write(&f)).await, Ok(None)),
                None => false,
            };
            self.dropped = self.dropped.saturating_add(u32::from(!sent));
        }
        if self.dropped != before {
            defmt::warn!("CAN: {} frames dropped so far", self.dropped);
        }
    }
}

/// What wakes a control loop.
#[derive(Debug)]
pub enum Event {
    /// The ticker's next period began.
    Tick,
    /// A robot-bus frame arrived.
    Frame(ClassicFrame),
}

/// Waits for the next tick of `ticker` or the next protocol frame from `rx`; receive errors and
/// frames the protocol never uses are logged and skipped. Both futures are cancel-safe, so the
/// one that loses the race loses nothing.
pub async fn next(ticker: &mut Ticker, rx: &mut CanRx<'_>) -> Event {
    loop {
        match select(ticker.next(), rx.read()).await {
            Either::First(()) => return Event::Tick,
            Either::Second(Ok(envelope)) => {
                if let Some(frame) = from_wire(&envelope.frame) {
                    return Event::Frame(frame);
                }
            }
            Either::Second(Err(e)) => defmt::warn!("CAN error {}", e),
        }
    }
}

/// The protocol's frame for a received one (`ClassicFrame::from_can`, the conversion the SocketCAN
/// port uses too); `None` for an extended id or a remote frame, which the protocol never uses.
pub fn from_wire(frame: &Frame) -> Option<ClassicFrame> {
    ClassicFrame::from_can(frame)
}

/// The wire frame of a protocol frame; its id is standard and its data at most 8 bytes by type.
pub fn to_wire(frame: &ClassicFrame) -> Option<Frame> {
    frame.to_can()
}
