//! Replay of a recorded log onto a bus: the frames of a candump log ([`crate::record::parse_candump`])
//! sent again in order and at their recorded spacing, as can-utils' canplayer does, onto any
//! [`CanBus`] (a SocketCAN interface, or an in-process hub for tests and offline analysis).

use crate::bus::{BusError, CanBus};
use crate::hub::Delivery;

/// Sends `log`'s frames on `bus` in order, first calling `wait_until(t)` with each frame's time
/// relative to the first frame's, s; returns how many were sent.
pub fn replay(
    log: &[Delivery],
    bus: &mut impl CanBus,
    mut wait_until: impl FnMut(f64),
) -> Result<usize, BusError> {
    let Some(start) = log.first().map(|d| d.at) else { return Ok(0) };
    for d in log {
        wait_until(d.at - start);
        bus.send(&d.frame)?;
    }
    Ok(log.len())
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::rc::Rc;
    use std::time::Duration;

    use super::*;
    use crate::SilConfig;
    use crate::hub::{Clock, Hub, HubPort, LinkFaults};
    use crate::lockstep::Sil;
    use crate::record::{parse_candump, write_candump};

    #[test]
    fn a_replayed_log_carries_the_recorded_frames_at_their_times() {
        let mut cfg = SilConfig::new(5);
        cfg.record = true;
        let mut sil = Sil::new(cfg).unwrap();
        sil.run(0.3, |_| {}).unwrap();
        let mut text = Vec::new();
        write_candump(&mut text, "vcan0", sil.robot_bus().recording()).unwrap();
        let log: Vec<Delivery> =
            parse_candump(std::str::from_utf8(&text).unwrap()).unwrap().into_iter().map(|(_, d)| d).collect();
        assert!(log.len() > 500);

        let clock = Clock::default();
        let hub = Rc::new(RefCell::new(Hub::new("vcan0", 1_000_000, LinkFaults::default(), 0)));
        hub.borrow_mut().record();
        let mut player = HubPort::attach(&hub, &clock);
        let mut listener = HubPort::attach(&hub, &clock);
        let t0 = log[0].at;
        let mut heard = Vec::new();
        let sent = replay(&log, &mut player, |t| {
            clock.set(t, t + 1e-4);
            heard.extend(std::iter::from_fn(|| listener.recv(Duration::from_micros(100)).unwrap()));
        })
        .unwrap();
        clock.set(1.0, 2.0);
        heard.extend(std::iter::from_fn(|| listener.recv(Duration::from_millis(10)).unwrap()));
        assert_eq!(sent, log.len());
        assert_eq!(heard, log.iter().map(|d| d.frame).collect::<Vec<_>>(), "every frame, in order");
        // Each frame ends on the replay bus within a frame time of when it ended on the recording.
        for (played, recorded) in hub.borrow().recording().iter().zip(&log) {
            assert!((played.at - (recorded.at - t0)).abs() < 2e-4, "{} vs {}", played.at, recorded.at - t0);
        }
    }
}
