//! A joint that reports a latched fault gets no more commands; the others carry on.

use snake_protocol::units::{Angle, Speed, Torque};
use snake_protocol::{Axis, Fault, FaultSet, JointState, LimitSet, Message, ModuleId};

use super::{drain, setpoint_modules};
use crate::Brain;

const MODULES: u8 = 5;

/// Per period, the modules whose `axis` got a setpoint.
fn commanded(b: &mut Brain, t: f32, axis: Axis) -> Vec<u8> {
    b.on_period(t);
    setpoint_modules(&drain(b), axis)
}

/// Module `m`'s yaw state with `faults` latched.
fn state(m: u8, faults: FaultSet) -> snake_protocol::ClassicFrame {
    Message::JointState(JointState {
        source: ModuleId::new(m).unwrap(),
        axis: Axis::Yaw,
        angle: Angle::ZERO,
        speed: Speed::ZERO,
        torque: Torque::ZERO,
        faults,
        limits: LimitSet::EMPTY,
    })
    .encode()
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
