//! A joint that reports a latched fault gets no more commands; the others carry on.

use snake_protocol::units::{Angle, Speed, Torque};
use snake_protocol::{Axis, Fault, FaultSet, JointState, LimitSet, Message, ModuleId};

use crate::Brain;

const MODULES: u8 = 5;

/// Per period, the modules whose `axis` got a setpoint.
fn commanded(b: &mut Brain, t: f32, axis: Axis) -> Vec<u8> {
    b.on_period(t);
    std::iter::from_fn(|| b.poll_transmit())
        .filter_map(|f| match Message::decode(f.id().raw(), f.data()) {
            Ok(Message::Setpoint(s)) if s.axis == axis => match s.dest {
                snake_protocol::Destination::Module(m) => Some(m.get()),
                snake_protocol::Destination::All => None,
            },
            _ => None,
        })
        .collect()
}

#[test]
fn a_faulted_joint_is_no_longer_commanded() {
    let mut b = Brain::new(crate::tests::config(MODULES));
    assert_eq!(commanded(&mut b, 0.0, Axis::Pitch), [1, 2, 3, 4], "held straight at boot");
    assert_eq!(commanded(&mut b, 0.01, Axis::Yaw), [1, 2, 3, 4]);
    let mut stuck = FaultSet::EMPTY;
    stuck.insert(Fault::Stuck);
    let state = Message::JointState(JointState {
        source: ModuleId::new(2).unwrap(),
        axis: Axis::Yaw,
        angle: Angle::ZERO,
        speed: Speed::ZERO,
        torque: Torque::ZERO,
        faults: stuck,
        limits: LimitSet::EMPTY,
    });
    b.on_frame(&state.encode());
    for k in 2..10 {
        assert_eq!(commanded(&mut b, k as f32 * 0.01, Axis::Yaw), [1, 3, 4], "period {k}");
    }
}
