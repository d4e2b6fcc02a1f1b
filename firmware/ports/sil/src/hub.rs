//! The in-process CAN bus: deterministic, on virtual time, with arbitration and bit timing.
//!
//! Frames wait in the hub until the bus is free; then, of all frames submitted by that instant, the
//! lowest identifier wins (ties: the earlier submission), occupies the bus for its bit times at the
//! hub's bit rate and reaches every other port when its transmission ends. So latency and load come
//! out of the arbitration, not a guess. Link faults (dropped, duplicated, delayed and corrupted
//! frames) are drawn from a seeded generator, so a faulty run is as repeatable as a clean one.

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::rc::Rc;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::bus::{BusError, CanBus};
use crate::frame::BusFrame;

/// Bits an error frame takes: error flag (6), echoes (up to 6), delimiter (8), intermission (3).
const ERROR_FRAME_BITS: u32 = 23;

/// Link faults, each a probability per transmitted frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkFaults {
    /// The frame reaches no receiver (an overrun everywhere).
    pub drop: f64,
    /// The frame reaches the receivers twice (an error in the last bit of end-of-frame makes the
    /// transmitter repeat a frame the receivers already took).
    pub duplicate: f64,
    /// The frame reaches the receivers `delay_s` late.
    pub delay: f64,
    /// How late a delayed frame arrives, s.
    pub delay_s: f64,
    /// The transmission is corrupted: every controller flags an error frame, and the transmitter
    /// sends the frame again (CAN's automatic retransmission).
    pub corrupt: f64,
}

impl LinkFaults {
    /// Whether any fault has a non-zero rate.
    pub fn any(&self) -> bool {
        self.drop > 0.0 || self.duplicate > 0.0 || self.delay > 0.0 || self.corrupt > 0.0
    }
}

/// What the hub has carried.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HubStats {
    /// Frames transmitted successfully.
    pub frames: u64,
    /// Bus time used, s (frames, retransmissions and error frames).
    pub busy_s: f64,
    /// Longest time from submission to delivery, s.
    pub max_latency_s: f64,
    /// Error frames (corrupted transmissions).
    pub error_frames: u64,
    /// Frames no receiver got.
    pub dropped: u64,
    /// Frames delivered twice.
    pub duplicated: u64,
    /// Frames delivered late.
    pub delayed: u64,
}

#[derive(Clone, Copy, Debug)]
struct Pending {
    at: f64,
    order: u64,
    from: usize,
    frame: BusFrame,
}

/// A frame as delivered, with its time: what recordings hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delivery {
    /// When its transmission ended, s.
    pub at: f64,
    /// The frame.
    pub frame: BusFrame,
}

/// The bus.
#[derive(Debug)]
pub struct Hub {
    name: String,
    bitrate: f64,
    free_at: f64,
    queue: Vec<Pending>,
    order: u64,
    inboxes: Vec<VecDeque<Delivery>>,
    /// Acceptance filter of each port, `(id, mask)`, as CAN controllers have.
    filters: Vec<Option<(u16, u16)>>,
    stats: HubStats,
    faults: LinkFaults,
    rng: ChaCha8Rng,
    record: Option<Vec<Delivery>>,
}

impl Hub {
    /// A bus called `name` (as logs name it) at `bitrate` bit/s.
    pub fn new(name: &str, bitrate: u32, faults: LinkFaults, seed: u64) -> Self {
        Self {
            name: name.to_owned(),
            bitrate: f64::from(bitrate.max(1)),
            free_at: 0.0,
            queue: Vec::new(),
            order: 0,
            inboxes: Vec::new(),
            filters: Vec::new(),
            stats: HubStats::default(),
            faults,
            rng: ChaCha8Rng::seed_from_u64(seed),
            record: None,
        }
    }

    /// Keeps every delivered frame for a log.
    pub fn record(&mut self) {
        self.record.get_or_insert_with(Vec::new);
    }

    /// The recorded frames, in delivery order.
    pub fn recording(&self) -> &[Delivery] {
        self.record.as_deref().unwrap_or(&[])
    }

    /// The bus's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What it carried.
    pub fn stats(&self) -> HubStats {
        self.stats
    }

    /// Adds a port and returns its index.
    pub fn attach(&mut self) -> usize {
        self.inboxes.push(VecDeque::new());
        self.filters.push(None);
        self.inboxes.len() - 1
    }

    /// Port `port` receives only frames whose identifier matches `id` on the bits of `mask`.
    pub fn set_filter(&mut self, port: usize, id: u16, mask: u16) {
        if let Some(f) = self.filters.get_mut(port) {
            *f = Some((id, mask));
        }
    }

    /// Submits `frame` from port `from` at time `at`.
    pub fn submit(&mut self, from: usize, frame: BusFrame, at: f64) {
        self.queue.push(Pending { at, order: self.order, from, frame });
        self.order += 1;
    }

    /// Transmits, in arbitration order, every frame whose transmission can start before `until`.
    pub fn advance(&mut self, until: f64) {
        loop {
            let Some(earliest) = self.queue.iter().map(|p| p.at).reduce(f64::min) else { return };
            let start = self.free_at.max(earliest);
            if start >= until {
                return;
            }
            let Some(winner) = self
                .queue
                .iter()
                .enumerate()
                .filter(|(_, p)| p.at <= start)
                .min_by_key(|(_, p)| (p.frame.id(), p.order))
                .map(|(i, _)| i)
            else {
                return;
            };
            let p = self.queue[winner];
            let duration = f64::from(p.frame.bits()) / self.bitrate;
            if self.faults.corrupt > 0.0 && self.rng.random_bool(self.faults.corrupt.min(1.0)) {
                // Destroyed part-way; an error frame follows and the frame stays queued.
                let lost = duration / 2.0 + f64::from(ERROR_FRAME_BITS) / self.bitrate;
                self.free_at = start + lost;
                self.stats.busy_s += lost;
                self.stats.error_frames += 1;
                continue;
            }
            self.queue.swap_remove(winner);
            let end = start + duration;
            self.free_at = end;
            self.stats.busy_s += duration;
            self.stats.frames += 1;
            let mut copies = 1;
            let mut at = end;
            if self.faults.drop > 0.0 && self.rng.random_bool(self.faults.drop.min(1.0)) {
                self.stats.dropped += 1;
                copies = 0;
            } else if self.faults.duplicate > 0.0 && self.rng.random_bool(self.faults.duplicate.min(1.0)) {
                self.stats.duplicated += 1;
                copies = 2;
            } else if self.faults.delay > 0.0 && self.rng.random_bool(self.faults.delay.min(1.0)) {
                self.stats.delayed += 1;
                at += self.faults.delay_s;
            }
            self.stats.max_latency_s = self.stats.max_latency_s.max(at - p.at);
            for _ in 0..copies {
                let d = Delivery { at, frame: p.frame };
                if let Some(r) = &mut self.record {
                    r.push(d);
                }
                let id = p.frame.id().raw();
                for (i, (inbox, filter)) in self.inboxes.iter_mut().zip(&self.filters).enumerate() {
                    let accepted = filter.is_none_or(|(want, mask)| id & mask == want & mask);
                    if i != p.from && accepted {
                        // Delayed frames are rare: insert them in time order.
                        let pos = inbox.iter().rposition(|q| q.at <= at).map_or(0, |k| k + 1);
                        inbox.insert(pos, d);
                    }
                }
            }
        }
    }

    /// The next frame for port `port` delivered by `until`.
    pub fn take(&mut self, port: usize, until: f64) -> Option<Delivery> {
        let inbox = self.inboxes.get_mut(port)?;
        if inbox.front()?.at <= until { inbox.pop_front() } else { None }
    }

    /// Forgets what waits for `port` (a node that crashed loses its receive buffer).
    pub fn flush(&mut self, port: usize) {
        if let Some(inbox) = self.inboxes.get_mut(port) {
            inbox.clear();
        }
        self.queue.retain(|p| p.from != port);
    }
}

/// The virtual time of an in-process run: the current step's start, and the horizon no port may
/// look past (the step's deadline). Arbitration at an instant must know every frame submitted by
/// then, so nothing is transmitted beyond what the nodes have had the chance to submit.
#[derive(Debug, Default)]
pub struct VirtualClock {
    now: Cell<f64>,
    horizon: Cell<f64>,
}

impl VirtualClock {
    /// Starts a step at `now` whose frames must be handled by `horizon`.
    pub fn set(&self, now: f64, horizon: f64) {
        self.now.set(now);
        self.horizon.set(horizon.max(now));
    }

    /// The step's start.
    pub fn now(&self) -> f64 {
        self.now.get()
    }
}

/// The clock every port of an in-process run shares.
pub type Clock = Rc<VirtualClock>;

/// One node's port on a shared [`Hub`].
#[derive(Debug)]
pub struct HubPort {
    hub: Rc<RefCell<Hub>>,
    port: usize,
    clock: Clock,
    /// This node's time: the later of the shared clock and the last frame it received.
    local: f64,
}

impl HubPort {
    /// Attaches a new port to `hub`.
    pub fn attach(hub: &Rc<RefCell<Hub>>, clock: &Clock) -> Self {
        let port = hub.borrow_mut().attach();
        Self { hub: Rc::clone(hub), port, clock: Rc::clone(clock), local: 0.0 }
    }

    fn now(&self) -> f64 {
        self.local.max(self.clock.now())
    }

    /// Drops everything waiting for this port, and what it queued but did not send yet.
    pub fn flush(&mut self) {
        self.hub.borrow_mut().flush(self.port);
    }

    /// Receives only frames whose identifier matches `id` on the bits of `mask`.
    pub fn set_filter(&mut self, id: u16, mask: u16) {
        self.hub.borrow_mut().set_filter(self.port, id, mask);
    }

    /// Drops what was delivered to this port, keeping what it queued.
    pub fn flush_inbox(&mut self) {
        if let Some(inbox) = self.hub.borrow_mut().inboxes.get_mut(self.port) {
            inbox.clear();
        }
    }
}

impl CanBus for HubPort {
    fn send(&mut self, frame: &BusFrame) -> Result<(), BusError> {
        if !frame.is_valid() {
            return Err(BusError::BadFrame);
        }
        let now = self.now();
        self.hub.borrow_mut().submit(self.port, *frame, now);
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<BusFrame>, BusError> {
        let until = (self.now() + timeout.as_secs_f64()).min(self.clock.horizon.get());
        let mut hub = self.hub.borrow_mut();
        hub.advance(until);
        Ok(hub.take(self.port, until).map(|d| {
            self.local = self.local.max(d.at);
            d.frame
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snake_protocol::{CanId, ClassicFrame};

    fn frame(id: u16) -> BusFrame {
        BusFrame::Classic(ClassicFrame::new(CanId::from_raw(id).unwrap(), &[0xAA; 8]).unwrap())
    }

    #[test]
    fn lowest_id_wins_and_bit_times_add_up() {
        let hub = Rc::new(RefCell::new(Hub::new("test", 1_000_000, LinkFaults::default(), 0)));
        let clock = Clock::default();
        clock.set(0.0, 10.0);
        let mut a = HubPort::attach(&hub, &clock);
        let mut b = HubPort::attach(&hub, &clock);
        for id in [0x300, 0x100, 0x200] {
            a.send(&frame(id)).unwrap();
        }
        let got: Vec<u16> =
            std::iter::from_fn(|| b.recv(Duration::from_millis(1)).unwrap()).map(|f| f.id().raw()).collect();
        assert_eq!(got, [0x100, 0x200, 0x300]);
        let stats = hub.borrow().stats();
        let bits: u32 = [0x100, 0x200, 0x300].iter().map(|id| frame(*id).bits()).sum();
        assert!((stats.busy_s - f64::from(bits) * 1e-6).abs() < 1e-12);
        assert!(
            (stats.max_latency_s - f64::from(bits) * 1e-6).abs() < 1e-12,
            "the last waited for the others"
        );
        // The sender does not hear itself.
        assert!(a.recv(Duration::from_millis(1)).unwrap().is_none());
    }

    #[test]
    fn a_frame_arrives_only_after_its_transmission() {
        let hub = Rc::new(RefCell::new(Hub::new("test", 500_000, LinkFaults::default(), 0)));
        let clock = Clock::default();
        clock.set(0.0, 10.0);
        let mut a = HubPort::attach(&hub, &clock);
        let mut b = HubPort::attach(&hub, &clock);
        a.send(&frame(0x123)).unwrap();
        let bits = frame(0x123).bits();
        let early = Duration::from_secs_f64(f64::from(bits) / 500_000.0 * 0.99);
        assert!(b.recv(early).unwrap().is_none());
        assert!(b.recv(Duration::from_millis(1)).unwrap().is_some());
    }

    #[test]
    fn filters_pass_only_matching_identifiers() {
        let hub = Rc::new(RefCell::new(Hub::new("test", 1_000_000, LinkFaults::default(), 0)));
        let clock = Clock::default();
        clock.set(0.0, 10.0);
        let mut a = HubPort::attach(&hub, &clock);
        let mut b = HubPort::attach(&hub, &clock);
        b.set_filter(0x140, 0x7C0);
        for id in [0x141, 0x181, 0x17F] {
            a.send(&frame(id)).unwrap();
        }
        let got: Vec<u16> =
            std::iter::from_fn(|| b.recv(Duration::from_millis(1)).unwrap()).map(|f| f.id().raw()).collect();
        assert_eq!(got, [0x141, 0x17F]);
    }

    #[test]
    fn corrupted_frames_are_retransmitted_and_counted() {
        let faults = LinkFaults { corrupt: 0.5, ..LinkFaults::default() };
        let hub = Rc::new(RefCell::new(Hub::new("test", 1_000_000, faults, 3)));
        let clock = Clock::default();
        clock.set(0.0, 10.0);
        let mut a = HubPort::attach(&hub, &clock);
        let mut b = HubPort::attach(&hub, &clock);
        for i in 0..100 {
            a.send(&frame(0x100 + i)).unwrap();
        }
        let got = std::iter::from_fn(|| b.recv(Duration::from_secs(1)).unwrap()).count();
        assert_eq!(got, 100, "every frame gets through in the end");
        assert!(hub.borrow().stats().error_frames > 20);
    }
}
