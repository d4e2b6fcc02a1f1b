//! A joint that reports a latched fault gets no more commands; the others carry on.

use snake_protocol::units::{Angle, Speed, Torque};
use snake_protocol::{
    Axis, AxisMask, Command, Destination, Fault, FaultSet, JointState, LimitSet, Message, ModuleId,
    NodeCommand,
};

use super::{drain, setpoint_modules};
use crate::{Brain, STALL_SETTLE_S, START_RAMP_S};

const MODULES: u8 = 5;

/// Per period, the modules whose `axis` got a setpoint.
fn commanded(b: &mut Brain, t: f32, axis: Axis) -> Vec<u8> {
    b.on_period(t);
    setpoint_modules(&drain(b), axis)
}

/// Module `m`'s yaw state with `faults` latched.
fn yaw_state(m: u8, faults: FaultSet) -> JointState {
    JointState {
        source: ModuleId::new(m).unwrap(),
        axis: Axis::Yaw,
        angle: Angle::ZERO,
        speed: Speed::ZERO,
        torque: Torque::ZERO,
        faults,
        limits: LimitSet::EMPTY,
    }
}

/// [`yaw_state`] as a frame.
fn state(m: u8, faults: FaultSet) -> snake_protocol::ClassicFrame {
    Message::JointState(yaw_state(m, faults)).encode()
}

#[test]
fn a_faulted_joint_is_no_longer_commanded() {
    let mut b = Brain::new(crate::tests::config(MODULES));
    assert_eq!(commanded(&mut b, 0.0, Axis::Pitch), [1, 2, 3, 4], "held straight at boot");
    assert_eq!(commanded(&mut b, 0.01, Axis::Yaw), [1, 2, 3, 4]);
    let mut stuck = FaultSet::EMPTY;
    stuck.insert(Fault::Stuck);
    for k in 2..10 {
        for m in 1..MODULES {
            b.on_frame(&state(m, if m == 2 { stuck } else { FaultSet::EMPTY }));
        }
        assert_eq!(commanded(&mut b, k as f32 * 0.01, Axis::Yaw), [1, 3, 4], "period {k}");
    }
}

/// A node that falls silent is a passive link: no more commands until it speaks again.
#[test]
fn a_lost_node_is_not_commanded_until_it_speaks_again() {
    let mut b = Brain::new(crate::tests::config(MODULES));
    let lost_after = b.config().lost_after;
    // Module 3 is silent in periods 3 to 6: last heard in period 2, lost from period 2 + lost_after.
    for k in 0..10 {
        for m in (1..MODULES).filter(|&m| m != 3 || !(3..7).contains(&k)) {
            b.on_frame(&state(m, FaultSet::EMPTY));
        }
        let lost = (2 + lost_after as usize..7).contains(&k);
        let expected: &[u8] = if lost { &[1, 2, 4] } else { &[1, 2, 3, 4] };
        assert_eq!(commanded(&mut b, k as f32 * 0.01, Axis::Yaw), expected, "period {k}");
        if k == 6 {
            assert_eq!(b.observed().chain.passive_modules().collect::<Vec<_>>(), [3]);
        }
    }
    assert_eq!(b.observed().chain.passive_modules().count(), 0);
    let chain = b.observed().chain;
    assert_eq!((chain.modules, chain.rejoins, b.observed().lost), (MODULES, 1, 1));
}

/// A joint that latched Stuck alone while the serpenoid's start formed the wave is taken back once,
/// `STALL_SETTLE_S` after the ramp; one that latched more stays off, as does a stuck joint of the
/// other axis, which the wave does not move, and a stall the joint latches again after that stands.
#[test]
fn joints_the_start_stalled_are_taken_back_once() {
    let mut b = Brain::new(crate::tests::config(MODULES));
    let set = |faults: &[Fault]| faults.iter().copied().collect::<FaultSet>();
    let (stuck, also_unpowered) = (set(&[Fault::Stuck]), set(&[Fault::Stuck, Fault::Unpowered]));
    let rearm = START_RAMP_S + STALL_SETTLE_S;
    // Module 2 stalls at 0.3 s and module 3 latches more; each latch stands on the node until cleared.
    let mut latched = [FaultSet::EMPTY; MODULES as usize];
    let mut clears = 0;
    for k in 0..=((rearm + 1.0) / 0.01).round() as usize {
        let t = k as f32 * 0.01;
        if (t - 0.3).abs() < 0.005 {
            latched[2] = stuck;
            latched[3] = also_unpowered;
        }
        for m in 1..MODULES {
            b.on_frame(&state(m, latched[usize::from(m)]));
        }
        if t > 0.305 {
            let pitch = JointState { axis: Axis::Pitch, faults: stuck, ..yaw_state(1, FaultSet::EMPTY) };
            b.on_frame(&Message::JointState(pitch).encode());
        }
        b.on_period(t);
        let msgs = drain(&mut b);
        for msg in &msgs {
            if let Message::NodeCommand(NodeCommand {
                dest: Destination::Module(m),
                command: Command::ClearFaults(axes),
            }) = msg
            {
                assert_eq!((m.get(), *axes), (2, AxisMask::YAW), "at {t:.2} s");
                assert!(t >= rearm - 0.005, "at {t:.2} s, before the body moves");
                latched[2] = FaultSet::EMPTY;
                clears += 1;
            }
        }
        let yaw = setpoint_modules(&msgs, Axis::Yaw);
        if t > 0.305 {
            let back = (rearm - 0.005..rearm + 0.505).contains(&t);
            assert_eq!(yaw.contains(&2), back, "module 2 at {t:.2} s");
            assert!(!yaw.contains(&3), "module 3 at {t:.2} s");
        }
        // Module 2 latches again after it was taken back: a lock, not a stall.
        if (t - (rearm + 0.5)).abs() < 0.005 {
            latched[2] = stuck;
        }
    }
    assert_eq!((clears, b.observed().stall_clears), (1, 1));
    for m in 1..MODULES {
        b.on_frame(&state(m, latched[usize::from(m)]));
    }
    assert_eq!(commanded(&mut b, rearm + 1.01, Axis::Yaw), [1, 4]);
}
