//! The brain finds its chain on the bus: it listens at boot, forms the chain from the nodes it
//! heard, drives a lost node's module as a passive link, and re-forms when a node beyond the tail
//! speaks.

use snake_policy::{MAX_WEIGHTS, PolicyKey};
use snake_protocol::units::{Angle, Position, Roll, Speed, Torque, Velocity};
use snake_protocol::{
    Axis, BodyState, FaultSet, Heartbeat, JointState, LimitSet, Message, Mode, ModuleId, NodeState, Source,
};

use super::{drain, setpoint_modules};
use crate::{Brain, DISCOVERY_S};

/// A shared actor's golden blob: it runs on any number of modules.
const SHARED: &[u8] = include_bytes!("../../../policy/golden/s8_h64.blob");
/// A dense actor's, for 5 modules.
const DENSE_5: &[u8] = include_bytes!("../../../policy/golden/n5_h16.blob");

fn heartbeat(m: u8) -> snake_protocol::ClassicFrame {
    heartbeat_in(m, [Mode::Off; 2])
}

fn heartbeat_in(m: u8, modes: [Mode; 2]) -> snake_protocol::ClassicFrame {
    Message::Heartbeat(Heartbeat {
        source: Source::Module(ModuleId::new(m).unwrap()),
        state: NodeState::Operational,
        modes,
        uptime_s: 1,
        rejected: 0,
        bus_errors: 0,
    })
    .encode()
}

/// One period at `t` after the `nodes` spoke: what the brain sent.
fn period(b: &mut Brain, t: f32, nodes: &[u8]) -> Vec<Message> {
    nodes.iter().for_each(|&m| b.on_frame(&heartbeat(m)));
    b.on_period(t);
    drain(b)
}

/// The modules a period's yaw setpoints went to.
fn yaw_commanded(msgs: &[Message]) -> Vec<u8> {
    setpoint_modules(msgs, Axis::Yaw)
}

#[test]
fn the_chain_is_formed_from_the_nodes_heard_at_boot_and_grows_when_one_appears_beyond_it() {
    // Configured for 5 modules; the bus has the joint nodes of modules 1, 2, 4, 5 and 6.
    let mut b = Brain::new(crate::BrainConfig { discover: true, ..crate::tests::config(5) });
    let nodes = [1, 2, 4, 5, 6];
    let dt = 0.02;
    let mut t = 0.0;
    while t < DISCOVERY_S - dt / 2.0 {
        let sent = period(&mut b, t, &nodes);
        assert!(
            sent.iter().all(|m| matches!(m, Message::Sync(_) | Message::Heartbeat(_))),
            "only the Sync and the heartbeat while listening: {sent:?}"
        );
        assert_eq!(b.observed().chain.modules, 0);
        t += dt;
    }
    let sent = period(&mut b, t, &nodes);
    let chain = b.observed().chain;
    assert_eq!((chain.modules, chain.found_at_boot, chain.reforms), (7, 7, 0));
    assert_eq!(chain.passive_modules().collect::<Vec<_>>(), [3], "never heard: a passive link");
    assert_eq!(yaw_commanded(&sent), nodes);
    assert_eq!(
        chain.to_string(),
        "7 modules (found 7 at boot from the nodes' heartbeats), module 3 a passive link \
         (node lost, joints unpowered), re-formed 0 times, 0 nodes rejoined"
    );

    // A node beyond the tail boots: the chain grows to it.
    t += dt;
    let sent = period(&mut b, t, &[1, 2, 4, 5, 6, 8]);
    let chain = b.observed().chain;
    assert_eq!((chain.modules, chain.reforms), (9, 1));
    assert_eq!(chain.passive_modules().collect::<Vec<_>>(), [3, 7]);
    assert_eq!(yaw_commanded(&sent), [1, 2, 4, 5, 6, 8]);
    assert!(
        chain.to_string().starts_with(
            "9 modules (found 7 at boot from the nodes' heartbeats), modules 3, 7 passive links"
        )
    );
}

/// Every input of an 8-module chain, at rest: body states of modules 1 to 8, yaw and pitch states
/// of joints 1 to 7, and heartbeats in Torque mode.
fn feed_chain(b: &mut Brain) {
    for m in 1..=8 {
        let module = ModuleId::new(m).unwrap();
        let body = BodyState {
            module,
            lateral: Position::ZERO,
            vx: Velocity::ZERO,
            vy: Velocity::ZERO,
            contact: true,
            roll: Roll::ZERO,
        };
        b.on_frame(&Message::BodyState(body).encode());
        if m == 8 {
            continue;
        }
        b.on_frame(&heartbeat_in(m, [Mode::Torque, Mode::Position]));
        for axis in Axis::ALL {
            let state = JointState {
                source: module,
                axis: *axis,
                angle: Angle::ZERO,
                speed: Speed::ZERO,
                torque: Torque::ZERO,
                faults: FaultSet::EMPTY,
                limits: LimitSet::EMPTY,
            };
            b.on_frame(&Message::JointState(state).encode());
        }
    }
}

#[test]
fn a_shared_policy_runs_on_the_chain_found_and_a_dense_one_only_on_its_own() {
    let signed = |blob: &[u8]| {
        [blob, &snake_policy::signed::trailer(blob, &PolicyKey::development_signer())[..]].concat()
    };
    for (blob, runs) in [(SHARED, true), (DENSE_5, false)] {
        // Configured (and the blob loaded) for 5 modules; the chain on the bus has 8.
        let mut b = Brain::new(crate::BrainConfig { discover: true, ..crate::tests::config(5) });
        let mut store = vec![0; MAX_WEIGHTS];
        let policy = b.load_policy(&signed(blob), &mut store).unwrap();
        let mut torques = 0;
        for k in 0..20 {
            feed_chain(&mut b);
            b.on_period_with(k as f32 * 0.02, Some(&policy));
            let sent = drain(&mut b);
            torques = (sent.iter())
                .map(|m| match m {
                    Message::GroupTorque(g) => g.torques.iter().flatten().count(),
                    _ => 0,
                })
                .sum();
        }
        assert_eq!(b.observed().chain.modules, 8);
        if runs {
            assert_eq!(torques, 7, "the shared policy drives every joint of the chain found");
        } else {
            assert_eq!(torques, 0);
            assert_eq!(b.observed().last_fallback, Some(crate::Fallback::WrongModules));
        }
    }
}
