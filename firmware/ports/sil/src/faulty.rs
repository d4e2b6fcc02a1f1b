//! Bus faults injected by a sender, for buses that cannot inject them themselves (SocketCAN; the
//! in-process hub has its own, modelled at the bus): frames dropped, sent twice, held back, or
//! corrupted, each at a rate per frame, drawn from a seeded generator.
//!
//! A corruption here flips one data bit of a frame that is then sent as valid: on vcan nothing
//! can raise an error frame, so this is the corruption a CRC failed to catch, the harder case for
//! the receivers, whose decoders must refuse or survive it.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use snake_protocol::{ClassicFrame, FdFrame};

use crate::bus::{BusError, CanBus};
use crate::frame::BusFrame;
use crate::hub::LinkFaults;

/// The faults of a node's process, as command-line options (`joint-node`, `brain-node`).
#[derive(Clone, Copy, Debug, Default, PartialEq, clap::Args)]
pub struct FaultArgs {
    /// Robot-bus frames this node drops, per frame.
    #[arg(long, default_value_t = 0.0)]
    pub drop: f64,
    /// Robot-bus frames this node sends twice, per frame.
    #[arg(long, default_value_t = 0.0)]
    pub duplicate: f64,
    /// Robot-bus frames this node sends 4 ms late, per frame.
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
    /// Robot-bus frames this node sends with one data bit flipped, per frame.
    #[arg(long, default_value_t = 0.0)]
    pub corrupt: f64,
    /// Seed of the fault draws.
    #[arg(long, default_value_t = 0)]
    pub fault_seed: u64,
}

impl FaultArgs {
    /// The rates, each checked to be a probability.
    pub fn faults(&self) -> Result<LinkFaults, String> {
        let rates = [
            ("drop", self.drop),
            ("duplicate", self.duplicate),
            ("delay", self.delay),
            ("corrupt", self.corrupt),
        ];
        if let Some((name, v)) = rates.iter().find(|(_, v)| !(0.0..=1.0).contains(v)) {
            return Err(format!("--{name} {v}: a rate is between 0 and 1"));
        }
        Ok(LinkFaults {
            drop: self.drop,
            duplicate: self.duplicate,
            delay: self.delay,
            delay_s: 0.004,
            corrupt: self.corrupt,
        })
    }

    /// The same options as arguments of a node process.
    pub fn to_args(&self) -> Vec<String> {
        let pairs = [
            ("--drop", self.drop),
            ("--duplicate", self.duplicate),
            ("--delay", self.delay),
            ("--corrupt", self.corrupt),
        ];
        let mut args: Vec<String> = pairs
            .iter()
            .filter(|(_, v)| *v > 0.0)
            .flat_map(|(k, v)| [k.to_string(), v.to_string()])
            .collect();
        args.extend(["--fault-seed".to_string(), self.fault_seed.to_string()]);
        args
    }
}

/// What a faulty sender did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SenderStats {
    /// Frames sent as asked.
    pub sent: u64,
    /// Frames never sent.
    pub dropped: u64,
    /// Frames sent twice.
    pub duplicated: u64,
    /// Frames held back.
    pub delayed: u64,
    /// Frames sent with a bit flipped.
    pub corrupted: u64,
}

/// A bus whose sends go through the faults.
#[derive(Debug)]
pub struct FaultySender<B> {
    inner: B,
    faults: LinkFaults,
    rng: ChaCha8Rng,
    held: VecDeque<(Instant, BusFrame)>,
    stats: SenderStats,
}

impl<B: CanBus> FaultySender<B> {
    /// `inner` with `faults` at its sends, drawn from `seed`.
    pub fn new(inner: B, faults: LinkFaults, seed: u64) -> Self {
        Self {
            inner,
            faults,
            rng: ChaCha8Rng::seed_from_u64(seed),
            held: VecDeque::new(),
            stats: SenderStats::default(),
        }
    }

    /// What it did so far.
    pub fn stats(&self) -> SenderStats {
        self.stats
    }

    /// Sends the held-back frames whose time has come; a late frame goes out at the sender's next
    /// send or receive, so its delay is at least `delay_s`.
    fn release(&mut self) -> Result<(), BusError> {
        let now = Instant::now();
        while self.held.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, frame)) = self.held.pop_front() {
                self.inner.send(&frame)?;
            }
        }
        Ok(())
    }

    fn roll(&mut self, rate: f64) -> bool {
        rate > 0.0 && self.rng.random_bool(rate.min(1.0))
    }
}

/// `frame` with one data bit flipped (a frame without data is sent as it is).
fn flip_bit(frame: &BusFrame, bit: usize) -> BusFrame {
    let mut data = frame.data().to_vec();
    if let Some(byte) = data.len().checked_mul(8).filter(|n| *n > 0).and_then(|n| data.get_mut((bit % n) / 8))
    {
        *byte ^= 1 << (bit % 8);
    }
    // The same length and identifier, so the frame is as valid as it was.
    match frame {
        BusFrame::Classic(f) => ClassicFrame::new(f.id(), &data).map_or(*frame, BusFrame::Classic),
        BusFrame::Fd(f) => FdFrame::new(f.id(), &data).map_or(*frame, BusFrame::Fd),
    }
}

impl<B: CanBus> CanBus for FaultySender<B> {
    fn send(&mut self, frame: &BusFrame) -> Result<(), BusError> {
        self.release()?;
        let f = self.faults;
        if self.roll(f.drop) {
            self.stats.dropped += 1;
            return Ok(());
        }
        if self.roll(f.delay) {
            self.stats.delayed += 1;
            self.held.push_back((Instant::now() + Duration::from_secs_f64(f.delay_s), *frame));
            return Ok(());
        }
        let frame = if self.roll(f.corrupt) {
            self.stats.corrupted += 1;
            let bit = self.rng.random_range(0..512);
            flip_bit(frame, bit)
        } else {
            *frame
        };
        self.inner.send(&frame)?;
        self.stats.sent += 1;
        if self.roll(f.duplicate) {
            self.stats.duplicated += 1;
            self.inner.send(&frame)?;
        }
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<BusFrame>, BusError> {
        self.release()?;
        self.inner.recv(timeout)
    }
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;

    use snake_protocol::CanId;

    use super::*;
    use crate::hub::{Clock, Hub, HubPort};

    fn frame(i: u8) -> BusFrame {
        BusFrame::Classic(ClassicFrame::new(CanId::from_raw(0x123).unwrap(), &[i, 0, 0, 0]).unwrap())
    }

    /// What a listener on a clean hub receives from a faulty sender of `n` frames.
    fn received(faults: LinkFaults, n: u8) -> (Vec<BusFrame>, SenderStats) {
        let clock = Clock::default();
        let hub = Rc::new(RefCell::new(Hub::new("vcan0", 1_000_000, LinkFaults::default(), 0)));
        let mut sender = FaultySender::new(HubPort::attach(&hub, &clock), faults, 7);
        let mut listener = HubPort::attach(&hub, &clock);
        clock.set(0.0, 10.0);
        for i in 0..n {
            sender.send(&frame(i)).unwrap();
        }
        let got = std::iter::from_fn(|| listener.recv(Duration::from_millis(100)).unwrap()).collect();
        (got, sender.stats())
    }

    #[test]
    fn every_fault_happens_at_its_rate_and_is_counted() {
        let (got, s) =
            received(LinkFaults { drop: 0.1, duplicate: 0.1, corrupt: 0.1, ..LinkFaults::default() }, 200);
        assert_eq!(s.sent + s.dropped, 200);
        assert_eq!(got.len() as u64, s.sent + s.duplicated);
        for (n, what) in [(s.dropped, "dropped"), (s.duplicated, "duplicated"), (s.corrupted, "corrupted")] {
            assert!((8..=35).contains(&n), "{n} {what} of 200 at 10 %");
        }
        let flipped = got.iter().filter(|f| f.data()[1..] != [0, 0, 0]).count()
            + got
                .windows(2)
                .filter(|w| w[0].data()[0] > w[1].data()[0] && w[1].data()[1..] == [0, 0, 0])
                .count();
        assert!(flipped > 0, "some corrupted frame shows a flipped bit");
        assert_eq!(
            received(LinkFaults::default(), 50).0,
            (0..50).map(frame).collect::<Vec<_>>(),
            "no faults: as sent"
        );
    }

    #[test]
    fn a_delayed_frame_goes_out_after_the_delay() {
        let clock = Clock::default();
        let hub = Rc::new(RefCell::new(Hub::new("vcan0", 1_000_000, LinkFaults::default(), 0)));
        let faults = LinkFaults { delay: 1.0, delay_s: 0.003, ..LinkFaults::default() };
        let mut sender = FaultySender::new(HubPort::attach(&hub, &clock), faults, 1);
        let mut listener = HubPort::attach(&hub, &clock);
        clock.set(0.0, 10.0);
        sender.send(&frame(1)).unwrap();
        sender.recv(Duration::ZERO).unwrap();
        assert_eq!(listener.recv(Duration::from_millis(100)).unwrap(), None, "held back");
        std::thread::sleep(Duration::from_millis(5));
        sender.recv(Duration::ZERO).unwrap();
        assert_eq!(listener.recv(Duration::from_millis(100)).unwrap(), Some(frame(1)));
        assert_eq!(sender.stats().delayed, 1);
    }

    #[test]
    fn rates_outside_zero_to_one_are_refused() {
        assert!(FaultArgs { drop: 1.5, ..FaultArgs::default() }.faults().is_err());
        assert!(FaultArgs { corrupt: -0.1, ..FaultArgs::default() }.faults().is_err());
        let args = FaultArgs { drop: 0.05, fault_seed: 3, ..FaultArgs::default() }.to_args();
        assert_eq!(args, ["--drop", "0.05", "--fault-seed", "3"]);
    }
}
