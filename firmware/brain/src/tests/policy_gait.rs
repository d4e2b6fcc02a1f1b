//! The policy gait source: its observation, its torque commands, blobs over the bus, and the
//! fallback to the serpenoid on stale inputs.

use snake_policy::{
    BlobError, Layer, Layout, MAX_HIDDEN, MAX_MODULES, MAX_WEIGHTS, Policy, Requant, Scratch, action,
};
use snake_protocol::transfer::{AckStatus, TransferKind, segments};
use snake_protocol::units::{Angle, Position, Roll, Speed, Torque, Velocity};
use snake_protocol::{
    Axis, BodyState, Command, Destination, Fault, FaultSet, GroupTorque, Heartbeat, JointState, LimitSet,
    Message, Mode, ModuleId, NodeCommand, NodeState, Setpoint, Source,
};

use snake_policy::modular::{Context, Flagged};
use snake_policy::residual::Base;

use super::drain;
use crate::{Brain, Fallback, Lie, POLICY_BLOB_BYTES};
use snake_policy::PolicyKey;

const N5: &[u8] = include_bytes!("../../../policy/golden/n5_h16.blob");
const N9: &[u8] = include_bytes!("../../../policy/golden/n9_h32.blob");
/// A fault-aware shared actor (`Window::FAULTS`).
const F8: &[u8] = include_bytes!("../../../policy/golden/f8_h64.blob");
const MODULES: u8 = 5;
const JOINTS: usize = MODULES as usize - 1;

/// `blob` signed with the development key, the brain's in these tests.
fn signed(blob: &[u8]) -> Vec<u8> {
    [blob, &snake_policy::signed::trailer(blob, &PolicyKey::development_signer())[..]].concat()
}

fn brain() -> Brain {
    Brain::new(crate::tests::config(MODULES))
}

fn module(i: usize) -> ModuleId {
    ModuleId::at_index(i).unwrap()
}

/// One period of robot-bus inputs, in counts: body (lateral, vx, vy) per module, yaw (angle,
/// speed) per joint. Spread past the observation limits, so clamping is covered.
#[derive(Clone, Copy)]
struct Inputs {
    bodies: [[i16; 3]; MODULES as usize],
    joints: [[i16; 2]; JOINTS],
}

impl Inputs {
    fn nth(k: u32) -> Self {
        let mut state = k.wrapping_mul(2_654_435_761).wrapping_add(1);
        let mut next = |span: i32| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            ((state >> 8) as i32 % (2 * span + 1) - span) as i16
        };
        Self {
            bodies: core::array::from_fn(|_| [next(2000), next(1300), next(1300)]),
            joints: core::array::from_fn(|_| [next(9000), next(1500)]),
        }
    }
}

/// Feeds `inputs` as the estimator's and the joints' frames, less the skipped ones.
fn feed(b: &mut Brain, inputs: &Inputs, skip_joint: Option<usize>, skip_body: Option<usize>) {
    feed_lying(b, inputs, Lie::Upright, skip_joint, skip_body);
}

/// [`feed`] for a robot lying `lie`: its gait axis reports the joint inputs in its own sense
/// (`Lie::sign`), the other axis the inputs as they are.
fn feed_lying(b: &mut Brain, inputs: &Inputs, lie: Lie, skip_joint: Option<usize>, skip_body: Option<usize>) {
    for (i, &[lateral, vx, vy]) in inputs.bodies.iter().enumerate().filter(|(i, _)| Some(*i) != skip_body) {
        let msg = Message::BodyState(BodyState {
            module: module(i),
            lateral: Position::from_raw(lateral),
            vx: Velocity::from_raw(vx),
            vy: Velocity::from_raw(vy),
            contact: true,
            roll: Roll::from_si(lie.nominal()),
        });
        b.on_frame(&msg.encode());
    }
    for (j, &[angle, speed]) in inputs.joints.iter().enumerate().filter(|(j, _)| Some(*j) != skip_joint) {
        for axis in Axis::ALL {
            let sign = if *axis == lie.gait_axis() { lie.sign() as i16 } else { 1 };
            let msg = Message::JointState(JointState {
                source: module(j),
                axis: *axis,
                angle: Angle::from_raw(sign * angle),
                speed: Speed::from_raw(sign * speed),
                torque: Torque::ZERO,
                faults: FaultSet::EMPTY,
                limits: LimitSet::EMPTY,
            });
            b.on_frame(&msg.encode());
        }
    }
}

fn heartbeats(b: &mut Brain, modes: [Mode; 2]) {
    for j in 0..JOINTS {
        let msg = Message::Heartbeat(Heartbeat {
            source: Source::Module(module(j)),
            state: NodeState::Operational,
            modes,
            uptime_s: 1,
            rejected: 0,
            bus_errors: 0,
        });
        b.on_frame(&msg.encode());
    }
}

fn yaw_setpoints(msgs: &[Message]) -> Vec<Setpoint> {
    msgs.iter()
        .filter_map(|m| match m {
            Message::Setpoint(s) if s.axis == Axis::Yaw => Some(*s),
            _ => None,
        })
        .collect()
}

/// The torque each joint of `axis` was commanded this period: the group frames', or in a period
/// that swaps the axes, the Torque-mode setpoints' (which then carry them all).
fn torques_sent(msgs: &[Message], axis: Axis) -> Vec<Torque> {
    match group_torques(msgs).first() {
        Some(g) => (0..JOINTS).map(|j| g.torque_for(module(j)).unwrap()).collect(),
        None => msgs
            .iter()
            .filter_map(|m| match m {
                Message::Setpoint(s) if s.axis == axis && s.mode == Mode::Torque => Some(s.torque),
                _ => None,
            })
            .collect(),
    }
}

fn group_torques(msgs: &[Message]) -> Vec<GroupTorque> {
    msgs.iter()
        .filter_map(|m| match m {
            Message::GroupTorque(g) => Some(*g),
            _ => None,
        })
        .collect()
}

#[test]
fn the_observation_from_frames_is_the_trainers_within_one_unit() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(N5), &mut store).unwrap();
    let layout = Layout::new(MODULES).unwrap();
    for k in 0..50 {
        let x = Inputs::nth(k);
        feed(&mut b, &x, None, None);
        let previous: Vec<f32> = b.previous_torques().iter().map(|t| t.to_si()).collect();
        let si = layout.observe_si(|signal, i| {
            use snake_policy::Signal::*;
            let [lateral, vx, vy] = x.bodies[i.min(JOINTS)];
            let [angle, speed] = x.joints[i.min(JOINTS - 1)];
            match signal {
                VelocityX => Velocity::from_raw(vx).to_si(),
                VelocityY => Velocity::from_raw(vy).to_si(),
                LateralPosition => Position::from_raw(lateral).to_si(),
                JointAngle => Angle::from_raw(angle).to_si(),
                JointSpeed => Speed::from_raw(speed).to_si(),
                PreviousTorque => previous.get(i).copied().unwrap_or(0.0),
            }
        });
        let q15 = b.observation().unwrap();
        assert_eq!(q15.len(), si.len());
        for (n, (&q, &f)) in q15.iter().zip(&si).enumerate() {
            assert!(
                (f64::from(q) - f64::from(f) * 32768.0).abs() <= 1.0,
                "period {k}, entry {n}: {q} vs {f}"
            );
        }
        b.on_period_with(k as f32 * 0.01, Some(&policy));
        drain(&mut b);
    }
    assert!(b.previous_torques().iter().any(|t| *t != Torque::ZERO), "previous torques were fed back");
}

#[test]
fn a_loaded_blob_drives_torque_commands_with_the_policys_actions() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(N5), &mut store).unwrap();
    for k in 0..3 {
        let x = Inputs::nth(k);
        feed(&mut b, &x, None, None);
        if k == 2 {
            heartbeats(&mut b, [Mode::Torque, Mode::Position]);
        }
        let actions = policy.act(&b.observation().unwrap(), &mut Scratch::new()).unwrap();
        let expected: Vec<Torque> =
            actions.iter().map(|&a| action::torque(snake_policy::Q15::from_bits(a))).collect();
        b.on_period_with(k as f32 * 0.01, Some(&policy));
        let msgs = drain(&mut b);
        let groups = group_torques(&msgs);
        assert_eq!(groups.len(), 1, "four joints fit one group frame");
        assert_eq!(torques_sent(&msgs, Axis::Yaw), expected);
        let setpoints = yaw_setpoints(&msgs);
        match k {
            // The switch, then joints whose heartbeat still says Off, get a Torque-mode setpoint.
            0 | 1 => {
                assert_eq!(setpoints.len(), JOINTS);
                for (s, t) in setpoints.iter().zip(&expected) {
                    assert_eq!((s.mode, s.torque), (Mode::Torque, *t));
                }
            }
            _ => assert!(setpoints.is_empty(), "joints in Torque mode get only the group frame"),
        }
        let pitch = msgs.iter().any(|m| matches!(m, Message::Setpoint(s) if s.axis == Axis::Pitch));
        assert_eq!(pitch, k == 0, "pitch joints are put at 0 once, in Position mode");
    }
    assert_eq!(b.observed().fallbacks, 0);
}

/// A fault-aware actor reads which joints the brain stopped driving: a latched fault's, from the
/// period its joint reports it.
#[test]
fn a_fault_aware_policy_is_told_the_joints_the_brain_no_longer_drives() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(F8), &mut store).unwrap();
    let stuck = FaultSet::from_iter([Fault::Stuck]);
    for k in 0..3 {
        feed(&mut b, &Inputs::nth(k), None, None);
        heartbeats(&mut b, [Mode::Torque, Mode::Position]);
        if k == 2 {
            let state = JointState {
                source: module(1),
                axis: Axis::Yaw,
                angle: Angle::from_raw(Inputs::nth(k).joints[1][0]),
                speed: Speed::from_raw(Inputs::nth(k).joints[1][1]),
                torque: Torque::ZERO,
                faults: stuck,
                limits: LimitSet::EMPTY,
            };
            b.on_frame(&Message::JointState(state).encode());
        }
        let observation = b.observation().unwrap();
        let flagged = Flagged(if k == 2 { 0b10 } else { 0 });
        let actions = policy.act_in(&observation, Context::flagged(flagged), &mut Scratch::new()).unwrap();
        let unflagged = policy.act(&observation, &mut Scratch::new()).unwrap();
        assert_eq!(actions == unflagged, k < 2, "period {k}: the flag moves the actions");
        let expected: Vec<Torque> =
            actions.iter().map(|&a| action::torque(snake_policy::Q15::from_bits(a))).collect();
        b.on_period_with(k as f32 * 0.01, Some(&policy));
        assert_eq!(torques_sent(&drain(&mut b), Axis::Yaw), expected, "period {k}");
    }
}

/// A residual actor's torques are added to its base's: the serpenoid at the clock's phase, tracked
/// by the base's PD from the joints' readings (here without steering, so with no offset).
#[test]
fn a_residual_policy_adds_its_actions_to_the_bases_torques() {
    let (modules, layers, _) = snake_policy::blob::decode(N5).unwrap();
    let mut buf = vec![0; 4096];
    let len = snake_policy::blob::encode(modules, &layers, Some(Base::SERPENOID), &mut buf).unwrap();
    let mut b = Brain::new(crate::BrainConfig { steering: None, ..crate::tests::config(MODULES) });
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(&buf[..len]), &mut store).unwrap();
    assert_eq!(policy.base(), Some(Base::SERPENOID));
    for k in 0..3 {
        let x = Inputs::nth(k);
        feed(&mut b, &x, None, None);
        let actions = policy.act(&b.observation().unwrap(), &mut Scratch::new()).unwrap();
        let context = Context { tick: k, ..Context::NONE };
        let expected: Vec<Torque> = (actions.iter().zip(&x.joints).enumerate())
            .map(|(j, (&a, &[angle, speed]))| {
                let own = action::torque(snake_policy::Q15::from_bits(a)).to_si();
                let (angle, speed) = (Angle::from_raw(angle).to_si(), Speed::from_raw(speed).to_si());
                Torque::saturating_from_si(own + Base::SERPENOID.torque(j, context, 0.0, angle, speed)).value
            })
            .collect();
        b.on_period_with(k as f32 * 0.02, Some(&policy));
        let sent = torques_sent(&drain(&mut b), Axis::Yaw);
        assert_eq!(sent, expected, "period {k}");
        let own: Vec<Torque> =
            actions.iter().map(|&a| action::torque(snake_policy::Q15::from_bits(a))).collect();
        assert_ne!(sent, own, "period {k}: the base adds to the actions");
    }
}

fn send_blob(b: &mut Brain, blob: &[u8], corrupt_segment: bool) -> Vec<AckStatus> {
    for (i, m) in segments(Destination::All, 7, TransferKind::PolicyBlob, blob).enumerate() {
        let mut frame = m.encode();
        if corrupt_segment && i == 40 {
            let mut data = frame.data().to_vec();
            data[3] ^= 0x10;
            frame = snake_protocol::ClassicFrame::new(frame.id(), &data).unwrap();
        }
        b.on_frame(&frame);
    }
    drain(b)
        .into_iter()
        .filter_map(|m| match m {
            Message::TransferAck(a) => Some(a.status),
            _ => None,
        })
        .collect()
}

#[test]
fn a_corrupted_forged_or_unsigned_blob_over_the_bus_is_refused_and_the_brain_stays_on_the_serpenoid() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let n5 = signed(N5);

    // Damaged on the wire: the transfer's CRC catches it, nothing is offered for loading.
    assert_eq!(send_blob(&mut b, &n5, true), [AckStatus::Ready, AckStatus::CrcMismatch]);
    assert!(!b.policy_received());
    assert!(b.load_received(&mut store).is_none());
    assert_eq!(b.observed().transfers_failed, 1);

    // Changed after it was signed: the transfer completes, the signature refuses it.
    let mut damaged = n5.clone();
    damaged[N5.len() / 2] ^= 0x01;
    assert_eq!(send_blob(&mut b, &damaged, false), [AckStatus::Ready, AckStatus::Complete]);
    assert!(b.policy_received());
    assert_eq!(b.load_received(&mut store).map(|r| r.err()), Some(Some(BlobError::BadSignature)));
    assert!(b.load_received(&mut store).is_none(), "an arrival is loaded once");
    assert!(store.iter().all(|&w| w == 0), "a refused signature leaves the store alone");

    // A valid blob without a signature, and one signed by another key.
    send_blob(&mut b, N5, false);
    assert_eq!(b.load_received(&mut store).map(|r| r.err()), Some(Some(BlobError::Unsigned)));
    let other = snake_policy::signed::SigningKey::from_bytes(&[9; 32]);
    let mis_keyed = [N5, &snake_policy::signed::trailer(N5, &other)[..]].concat();
    send_blob(&mut b, &mis_keyed, false);
    assert_eq!(b.load_received(&mut store).map(|r| r.err()), Some(Some(BlobError::WrongKey)));

    // A signed blob for nine modules is refused by a five-module brain.
    send_blob(&mut b, &signed(N9), false);
    assert_eq!(b.load_received(&mut store).map(|r| r.err()), Some(Some(BlobError::WrongModules)));
    let observed = b.observed();
    assert_eq!((observed.policy_refused, observed.last_refusal), (4, Some(BlobError::WrongModules)));

    // With no policy to pass, the period is the serpenoid's; the heartbeat reports the refusals.
    feed(&mut b, &Inputs::nth(0), None, None);
    b.on_period_with(0.0, None);
    let msgs = drain(&mut b);
    assert!(yaw_setpoints(&msgs).iter().all(|s| s.mode == Mode::Position));
    assert!(group_torques(&msgs).is_empty());
    let hb = msgs.iter().find_map(|m| match m {
        Message::Heartbeat(h) => Some(*h),
        _ => None,
    });
    assert_eq!(hb.unwrap().rejected, 5);

    // The intact signed blob over the bus loads and computes what the one from flash computes.
    assert_eq!(send_blob(&mut b, &n5, false), [AckStatus::Ready, AckStatus::Complete]);
    let policy = b.load_received(&mut store).unwrap().unwrap();
    let mut flash_store = vec![0; MAX_WEIGHTS];
    assert_eq!(policy, Policy::load(N5, MODULES, &mut flash_store).unwrap());
}

#[test]
fn a_received_blob_is_checked_before_the_caller_gives_up_its_policy() {
    let mut b = brain();
    let mut forged = signed(N5);
    forged[10] ^= 0x04;
    send_blob(&mut b, &forged, false);
    assert_eq!(b.check_received(), Some(Err(BlobError::BadSignature)));
    assert!(!b.policy_received() && b.check_received().is_none(), "a refused arrival is dropped");
    assert_eq!(b.observed().policy_refused, 1);
    send_blob(&mut b, &signed(N5), false);
    assert_eq!(b.check_received(), Some(Ok(())));
    let mut store = vec![0; MAX_WEIGHTS];
    assert!(b.load_received(&mut store).is_some_and(|p| p.is_ok()));
    assert_eq!(b.observed().policy_refused, 1);
}

#[test]
fn a_brain_without_an_inbox_refuses_every_transfer() {
    let mut b = Brain::<0>::with_inbox(crate::tests::config(MODULES));
    for m in segments(Destination::All, 1, TransferKind::PolicyBlob, N5) {
        b.on_frame(&m.encode());
    }
    assert!(!b.policy_received());
    assert_eq!(b.observed().transfers_failed, 2, "TooLarge, then NoSession for the End");
}

#[test]
fn stale_inputs_fall_back_to_the_serpenoid_and_are_counted() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(N5), &mut store).unwrap();
    let period = |b: &mut Brain, k: u32, skip_joint, skip_body| {
        feed(b, &Inputs::nth(k), skip_joint, skip_body);
        heartbeats(b, [Mode::Torque, Mode::Position]);
        b.on_period_with(k as f32 * 0.01, Some(&policy));
        drain(b)
    };
    let torque = |msgs: &[Message]| torques_sent(msgs, Axis::Yaw).len() == JOINTS;
    let serpenoid = |msgs: &[Message]| {
        group_torques(msgs).is_empty() && yaw_setpoints(msgs).iter().all(|s| s.mode == Mode::Position)
    };

    // Nothing heard before the first period.
    b.on_period_with(0.0, Some(&policy));
    assert!(serpenoid(&drain(&mut b)));
    assert_eq!(b.observed().last_fallback, Some(Fallback::StaleJoint(ModuleId::HEAD)));
    assert!(torque(&period(&mut b, 1, None, None)));

    // One lost joint state is tolerated, two are a lost joint.
    assert!(torque(&period(&mut b, 2, Some(1), None)));
    let msgs = period(&mut b, 3, Some(1), None);
    assert!(serpenoid(&msgs) && yaw_setpoints(&msgs).len() == JOINTS);
    assert_eq!(b.observed().last_fallback, Some(Fallback::StaleJoint(module(1))));
    assert!(b.previous_torques().is_empty(), "a serpenoid period sent no torque");

    // Back on fresh data, the policy takes over again, re-enabling Torque mode.
    let msgs = period(&mut b, 4, None, None);
    assert!(torque(&msgs) && yaw_setpoints(&msgs).iter().all(|s| s.mode == Mode::Torque));

    // A missing body state (the tail's feed) does the same.
    period(&mut b, 5, None, Some(4));
    assert!(serpenoid(&period(&mut b, 6, None, Some(4))));
    assert_eq!(b.observed().last_fallback, Some(Fallback::StaleBody(module(4))));
    assert_eq!(b.observed().fallbacks, 3);

    // A policy for another snake never runs.
    let mut other = vec![0; MAX_WEIGHTS];
    let nine = Policy::load(N9, 9, &mut other).unwrap();
    feed(&mut b, &Inputs::nth(7), None, None);
    b.on_period_with(0.07, Some(&nine));
    assert!(serpenoid(&drain(&mut b)));
    assert_eq!(b.observed().last_fallback, Some(Fallback::WrongModules));
}

#[test]
fn the_inbox_holds_the_largest_blob() {
    let inputs = 6 * usize::from(MAX_MODULES) - 3;
    let actions = usize::from(MAX_MODULES) - 1;
    let weights = vec![0x80u8; 2 * (inputs * MAX_HIDDEN + MAX_HIDDEN * MAX_HIDDEN + MAX_HIDDEN * actions)];
    let (w1, rest) = weights.split_at(2 * inputs * MAX_HIDDEN);
    let (w2, w3) = rest.split_at(2 * MAX_HIDDEN * MAX_HIDDEN);
    // The longest varints: a bias of -2^46 takes seven bytes, a mantissa of 2^31 - 1 five.
    let layer = |inputs: usize, outputs: usize, weights| Layer {
        inputs: inputs as u16,
        outputs: outputs as u16,
        weights,
        bias: (0..outputs).map(|_| -snake_policy::BIAS_LIMIT).collect(),
        scale: (0..outputs).map(|_| Requant { multiplier: i32::MAX, shift: -31 }).collect(),
    };
    let layers =
        [layer(inputs, MAX_HIDDEN, w1), layer(MAX_HIDDEN, MAX_HIDDEN, w2), layer(MAX_HIDDEN, actions, w3)];
    let mut buf = vec![0; 2 * POLICY_BLOB_BYTES];
    let len = snake_policy::blob::encode(MAX_MODULES, &layers, Some(Base::SERPENOID), &mut buf).unwrap();
    let signed_len = len + snake_policy::signed::TRAILER_BYTES;
    assert!(signed_len <= POLICY_BLOB_BYTES, "{signed_len} bytes signed");
    println!("largest blob: {len} bytes, {signed_len} signed");
    assert!(Policy::load(&buf[..len], MAX_MODULES, &mut vec![0; MAX_WEIGHTS]).is_ok());
}

#[test]
fn on_its_left_side_the_policy_drives_the_pitch_joints_in_their_sense() {
    // Lying on its left side the pitch joints' axes point down: the same body motion reads as the
    // negated angles on them, and the policy's torques go out negated, on the pitch axis.
    let mut store = vec![0; MAX_WEIGHTS];
    let (mut upright, mut lying) = (brain(), brain());
    let policy = upright.load_policy(&signed(N5), &mut store).unwrap();
    for k in 0..5 {
        let x = Inputs::nth(k);
        feed(&mut upright, &x, None, None);
        feed_lying(&mut lying, &x, Lie::LeftSide, None, None);
        upright.on_period_with(k as f32 * 0.01, Some(&policy));
        lying.on_period_with(k as f32 * 0.01, Some(&policy));
        let (a, b) = (drain(&mut upright), drain(&mut lying));
        assert_eq!(lying.lie(), Lie::LeftSide);
        let raw =
            |msgs: &[Message], axis| torques_sent(msgs, axis).iter().map(|t| t.raw()).collect::<Vec<_>>();
        let negated: Vec<i16> = raw(&a, Axis::Yaw).iter().map(|t| t.saturating_neg()).collect();
        assert_eq!(raw(&b, Axis::Pitch), negated, "period {k}");
        assert_eq!(negated.len(), JOINTS);
        let torque_setpoints = |msgs: &[Message], axis: Axis| {
            msgs.iter()
                .filter(|m| matches!(m, Message::Setpoint(s) if s.axis == axis && s.mode == Mode::Torque))
                .count()
        };
        if k == 0 {
            assert_eq!(torque_setpoints(&b, Axis::Pitch), JOINTS, "the pitch joints are switched to Torque");
            assert_eq!(torque_setpoints(&b, Axis::Yaw), 0);
            let gait_axis = b.iter().find_map(|m| match m {
                Message::NodeCommand(NodeCommand { command: Command::SetGaitAxis(a), .. }) => Some(*a),
                _ => None,
            });
            assert_eq!(gait_axis, Some(Axis::Pitch), "the nodes are told at boot");
        }
    }
    assert_eq!(lying.observed().fallbacks, 0);
}

#[test]
fn a_policy_rolled_over_mid_crawl_moves_to_the_pitch_joints_without_a_stray_group_frame() {
    let mut b = brain();
    let mut store = vec![0; MAX_WEIGHTS];
    let policy = b.load_policy(&signed(N5), &mut store).unwrap();
    for k in 0..3 {
        feed(&mut b, &Inputs::nth(k), None, None);
        b.on_period_with(k as f32 * 0.01, Some(&policy));
        drain(&mut b);
    }
    feed_lying(&mut b, &Inputs::nth(3), Lie::LeftSide, None, None);
    b.on_period_with(0.03, Some(&policy));
    let swap = drain(&mut b);
    assert_eq!(b.observed().swaps, 1);
    assert!(group_torques(&swap).is_empty(), "group frames would reach the old gait axis first");
    assert_eq!(torques_sent(&swap, Axis::Pitch).len(), JOINTS, "the pitch joints switch to Torque");
    let held: Vec<_> = swap
        .iter()
        .filter(|m| matches!(m, Message::Setpoint(s) if s.axis == Axis::Yaw && s.mode == Mode::Position))
        .collect();
    assert_eq!(held.len(), JOINTS, "the yaw joints leave Torque mode for Position at 0");
    feed_lying(&mut b, &Inputs::nth(4), Lie::LeftSide, None, None);
    heartbeats(&mut b, [Mode::Position, Mode::Torque]);
    b.on_period_with(0.04, Some(&policy));
    let next = drain(&mut b);
    assert_eq!(group_torques(&next).len(), 1, "then the group frames, now for pitch");
    assert_eq!(b.observed().fallbacks, 0);
}
