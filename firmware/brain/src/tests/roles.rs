//! The axes swapping roles when the robot rolls over: the brain's side.

use snake_protocol::units::{Angle, Position, Roll, Speed, Torque, Velocity};
use snake_protocol::{
    Axis, AxisMask, BodyState, Command, Destination, Fault, FaultReport, FaultSet, JointState, LimitSet,
    Message, Mode, ModuleId, NodeCommand,
};

use super::drain;
use crate::{Abort, Brain, FALL_SETTLE_S, Lie, Move, Posture, PostureError, RAMP_S, Status};

const MODULES: u8 = 5;
const JOINTS: usize = MODULES as usize - 1;
const DT: f32 = 0.01;

fn brain() -> Brain {
    Brain::new(crate::tests::config(MODULES))
}

fn module(j: usize) -> ModuleId {
    ModuleId::at_index(j).unwrap()
}

/// One period's frames from the robot: every module at `roll`, the joints at `angles` (yaw,
/// pitch).
fn feed(b: &mut Brain, roll_deg: f32, angles: &[[f32; 2]]) {
    for i in 0..usize::from(MODULES) {
        let msg = Message::BodyState(BodyState {
            module: module(i),
            lateral: Position::ZERO,
            vx: Velocity::ZERO,
            vy: Velocity::ZERO,
            contact: true,
            roll: Roll::from_si(roll_deg.to_radians()),
        });
        b.on_frame(&msg.encode());
    }
    for (j, pair) in angles.iter().enumerate() {
        for axis in Axis::ALL {
            let msg = Message::JointState(JointState {
                source: module(j),
                axis: *axis,
                angle: Angle::saturating_from_si(pair[axis.index()]).value,
                speed: Speed::ZERO,
                torque: Torque::ZERO,
                faults: FaultSet::EMPTY,
                limits: LimitSet::EMPTY,
            });
            b.on_frame(&msg.encode());
        }
    }
}

/// The Position-mode targets sent to `axis`, joint by joint.
fn targets(msgs: &[Message], axis: Axis) -> Vec<f32> {
    msgs.iter()
        .filter_map(|m| match m {
            Message::Setpoint(s) if s.axis == axis && s.mode == Mode::Position => Some(s.position.to_si()),
            _ => None,
        })
        .collect()
}

fn gait_axis_commands(msgs: &[Message]) -> Vec<Axis> {
    msgs.iter()
        .filter_map(|m| match m {
            Message::NodeCommand(NodeCommand { command: Command::SetGaitAxis(a), .. }) => Some(*a),
            _ => None,
        })
        .collect()
}

#[test]
fn rolled_onto_its_side_the_pitch_joints_take_the_gait_without_a_jump() {
    let mut b = brain();
    let gait = b.config().gait;
    // Upright and crawling: the yaw joints follow the serpenoid, the pitch joints sit at 0.
    let mut angles = [[0.0f32; 2]; JOINTS];
    let mut k = 0;
    while k < 100 {
        feed(&mut b, 0.0, &angles);
        b.on_period(k as f32 * DT);
        let yaw = targets(&drain(&mut b), Axis::Yaw);
        angles.iter_mut().zip(&yaw).for_each(|(a, y)| *a = [*y, 0.0]);
        k += 1;
    }
    assert_eq!(b.lie(), Lie::Upright);
    // Knocked onto its right side: the yaw joints are where the gait left them, the pitch
    // joints a little off 0 from the fall.
    let fallen: Vec<[f32; 2]> = angles.iter().enumerate().map(|(j, a)| [a[0], 0.05 * j as f32]).collect();
    let rolled_at = k as f32 * DT;
    feed(&mut b, 88.0, &fallen);
    b.on_period(rolled_at);
    let msgs = drain(&mut b);
    assert_eq!(b.lie(), Lie::RightSide);
    assert_eq!(b.observed().swaps, 1);
    assert_eq!(gait_axis_commands(&msgs), [Axis::Pitch], "the joints route group torques to pitch");
    assert_eq!(
        targets(&msgs, Axis::Yaw),
        [0.0; JOINTS],
        "the yaw joints straighten, shaped from where they are"
    );
    let first = targets(&msgs, Axis::Pitch);
    for (j, (t, a)) in first.iter().zip(&fallen).enumerate() {
        assert!((t - a[1]).abs() < 1e-3, "joint {j} starts from its angle: {t} vs {}", a[1]);
    }
    // The ramp: no target steps more than the gait itself moves in a period, plus the ramp's share.
    let mut last = first;
    let amplitude = gait.amplitude_deg.to_radians();
    let peak_step = gait.peak_speed_deg_s().to_radians() * DT + (amplitude + 0.2) * DT / RAMP_S;
    let mut worst = 0.0f32;
    for n in 1..=(2.0 * RAMP_S / DT) as usize {
        let t = rolled_at + n as f32 * DT;
        feed(&mut b, 90.0, &fallen);
        b.on_period(t);
        let msgs = drain(&mut b);
        assert!(gait_axis_commands(&msgs).is_empty(), "the swap is sent once");
        let now = targets(&msgs, Axis::Pitch);
        assert!(targets(&msgs, Axis::Yaw).is_empty(), "the yaw joints hold, kept alive by the Sync");
        for (a, b) in now.iter().zip(&last) {
            worst = worst.max((a - b).abs());
        }
        if t >= rolled_at + RAMP_S + DT {
            for (j, target) in now.iter().enumerate() {
                assert!((target - gait.angle(j, t)).abs() < 1e-3, "after the ramp, the serpenoid itself");
            }
        }
        last = now;
    }
    assert!(worst <= peak_step, "largest step {worst} rad against {peak_step}");
    // Back upright: yaw takes the gait again.
    feed(&mut b, 10.0, &fallen);
    b.on_period(rolled_at + 3.0);
    let msgs = drain(&mut b);
    assert_eq!((b.lie(), gait_axis_commands(&msgs)), (Lie::Upright, vec![Axis::Yaw]));
    assert_eq!(targets(&msgs, Axis::Pitch), [0.0; JOINTS]);
}

#[test]
fn after_a_fall_the_brain_rearms_joints_that_only_overspeed_latched() {
    let mut b = brain();
    let angles = [[0.0f32; 2]; JOINTS];
    let set = |faults: &[Fault]| faults.iter().copied().collect::<FaultSet>();
    // The fall latched: yaw 1 over-speed; yaw 2 over-speed and stuck; pitch 3 stuck.
    let latched = [
        (0, Axis::Yaw, set(&[Fault::OverSpeed])),
        (1, Axis::Yaw, set(&[Fault::OverSpeed, Fault::Stuck])),
        (2, Axis::Pitch, set(&[Fault::Stuck])),
    ];
    let period = |b: &mut Brain, k: usize, roll: f32| {
        feed(b, roll, &angles);
        for (j, axis, faults) in latched {
            if b.observed().fall_clears == 0 || j != 0 {
                b.on_frame(&Message::Fault(FaultReport { source: module(j), axis, faults }).encode());
            }
        }
        b.on_period(k as f32 * DT);
        drain(b)
    };
    for k in 0..10 {
        period(&mut b, k, 0.0);
    }
    let rolled = 10;
    period(&mut b, rolled, 90.0);
    assert_eq!(b.lie(), Lie::RightSide);
    let clears = |msgs: &[Message]| -> Vec<(Destination, AxisMask)> {
        msgs.iter()
            .filter_map(|m| match m {
                Message::NodeCommand(NodeCommand { dest, command: Command::ClearFaults(axes) }) => {
                    Some((*dest, *axes))
                }
                _ => None,
            })
            .collect()
    };
    let settle = (FALL_SETTLE_S / DT).round() as usize;
    let (at, msgs) = (rolled + 1..=rolled + settle + 1)
        .map(|k| (k, period(&mut b, k, 90.0)))
        .find(|(_, msgs)| !clears(msgs).is_empty())
        .expect("the brain re-arms");
    assert!(at >= rolled + settle, "not while the body may still move: {} s", (at - rolled) as f32 * DT);
    assert_eq!(
        clears(&msgs),
        [(Destination::Module(module(0)), AxisMask::YAW)],
        "only the joint that only overspeed latched"
    );
    assert_eq!(b.observed().fall_clears, 1);
    let held: Vec<ModuleId> = msgs
        .iter()
        .filter_map(|m| match m {
            Message::Setpoint(s) if s.axis == Axis::Yaw && s.mode == Mode::Position => Some(s.dest),
            _ => None,
        })
        .filter_map(|d| match d {
            Destination::Module(m) => Some(m),
            Destination::All => None,
        })
        .collect();
    assert_eq!(
        held,
        [module(0), module(2), module(3)],
        "the re-armed joint holds straight again; yaw 2 stays off"
    );
    for k in at + 1..at + 2 * settle {
        assert!(clears(&period(&mut b, k, 90.0)).is_empty(), "once per fall");
    }
}

/// The moves a brain lying at `roll_deg` sends for a posture raising joint 1 by 0.3 rad: (axis,
/// target) of each.
fn posture_moves(roll_deg: f32) -> (Brain, Vec<(Axis, f32)>) {
    let mut posture = Posture::new();
    posture.push(Move { module: module(0), target: 0.3, speed: 0.5, accel: 1.0 }).unwrap();
    posture.set_param(Axis::Pitch, snake_joint::PARAMS[0].id, 5.0).unwrap();
    let angles = [[0.0f32; 2]; JOINTS];
    let mut b = brain();
    let mut nodes = crate::tests::Nodes::new(JOINTS);
    b.start_posture(posture).unwrap();
    let mut moves = Vec::new();
    for k in 0..5 {
        feed(&mut b, roll_deg, &angles);
        b.on_period(k as f32 * DT);
        let mut msgs = drain(&mut b);
        let more = nodes.answer(&mut b, &msgs, 1.0);
        msgs.extend(more);
        moves.extend(msgs.iter().filter_map(|m| match m {
            Message::Setpoint(s) if s.dest == Destination::Module(module(0)) && s.speed.raw() != 0 => {
                Some((s.axis, s.position.to_si()))
            }
            _ => None,
        }));
    }
    (b, moves)
}

#[test]
fn a_posture_runs_on_the_vertical_axis_in_the_sense_that_raises_the_front() {
    // Started before the first period: the brain finds the robot's lie then, and counts no swap.
    let close = |moves: &[(Axis, f32)], axis: Axis, target: f32| {
        moves.len() == 1 && moves[0].0 == axis && (moves[0].1 - target).abs() < 1e-3
    };
    let (upright, moves) = posture_moves(0.0);
    assert!(close(&moves, Axis::Pitch, 0.3), "{moves:?}");
    assert_eq!(upright.planner().axis(), Axis::Pitch);
    // On its right side the yaw joints' axes point along -y: raising the front is a negative angle.
    let (right, moves) = posture_moves(90.0);
    assert!(close(&moves, Axis::Yaw, -0.3), "{moves:?}");
    assert_eq!((right.planner().axis(), right.observed().swaps), (Axis::Yaw, 0));
    let (_, moves) = posture_moves(-90.0);
    assert!(close(&moves, Axis::Yaw, 0.3), "{moves:?}");
    let (_, moves) = posture_moves(180.0);
    assert!(close(&moves, Axis::Pitch, -0.3), "{moves:?}");
}

#[test]
fn a_roll_mid_posture_drops_it_and_reloads_the_boot_parameters() {
    let (mut b, moves) = posture_moves(0.0);
    assert_eq!(moves.len(), 1);
    feed(&mut b, 180.0, &[[0.0; 2]; JOINTS]);
    b.on_period(1.0);
    let msgs = drain(&mut b);
    assert_eq!(b.lie(), Lie::UpsideDown);
    assert_eq!(b.planner().status(), Status::Aborted(Abort::Rolled));
    let reload = msgs.iter().any(|m| {
        matches!(m, Message::NodeCommand(NodeCommand { command: Command::LoadDefaults(AxisMask::PITCH), .. }))
    });
    assert!(reload, "the posture's tuning goes: {msgs:?}");
    assert_eq!(b.release_posture(), Err(PostureError::NothingToRelease));
}
