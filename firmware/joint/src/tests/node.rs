//! The module node over its frames: addressing, validation, watchdog, parameters, publication.

use snake_protocol::transfer::{self, ParamEntry, ParamSet, TransferKind};
use snake_protocol::units::Fixed16;
use snake_protocol::{
    Axis, AxisMask, Command as BusCommand, Destination, EStop, Fault, GroupIndex, GroupTorque, Message, Mode,
    ModuleId, NodeCommand, NodeState, ParamId, ParamOp, ParamRequest, ParamStatus, Setpoint, Source,
    StopCause, Sync,
};

use snake_protocol::auth::{Auth, AuthOp, AuthStatus, RobotSecret};

use super::plant::Plant;
use crate::{JointConfig, Node, NodeConfig};

const DT: f32 = 0.005;
/// The brain's period: two joint ticks.
const BRAIN_TICKS: usize = 2;
const ME: u8 = 3;

struct Rig {
    node: Node,
    plants: [Plant; 2],
    seq: u32,
    time: f32,
    torques: [f32; 2],
    sent: Vec<Message>,
}

impl Rig {
    fn new() -> Self {
        let id = ModuleId::new(ME).unwrap();
        let secret = RobotSecret::DEVELOPMENT.module(id);
        let node = Node::new(
            NodeConfig { id, dt: DT, heartbeat_s: 0.1, secret, boot_salt: 1 },
            JointConfig::default(),
        );
        Self {
            node,
            plants: [Plant::new(0.05), Plant::new(0.05)],
            seq: 0,
            time: 0.0,
            torques: [0.0; 2],
            sent: vec![],
        }
    }

    fn send(&mut self, msg: Message) {
        self.node.on_frame(&msg.encode());
    }

    /// The node's next frame, decoded.
    fn answer(&mut self) -> Option<Message> {
        self.node.poll_transmit().map(|f| Message::decode(f.id().raw(), f.data()).unwrap())
    }

    /// Opens a configuration session for `seconds` as the brain does, by challenge-response.
    fn open_session(&mut self, seconds: u8) {
        let module = self.node.id();
        self.send(Message::Auth(Auth { module, op: AuthOp::Request }));
        let Some(Message::Auth(Auth { op: AuthOp::Challenge { nonce }, .. })) = self.answer() else {
            panic!("no challenge")
        };
        let tag = RobotSecret::DEVELOPMENT.module(module).tag(module, &nonce, seconds);
        self.send(Message::Auth(Auth { module, op: AuthOp::Open { seconds, tag } }));
        let opened = AuthOp::Status { status: AuthStatus::Opened, seconds };
        assert_eq!(self.answer(), Some(Message::Auth(Auth { module, op: opened })));
    }

    fn tick(&mut self) {
        self.torques = self.node.tick(self.plants.each_ref().map(|p| Some(p.sensor())));
        for (plant, torque) in self.plants.iter_mut().zip(self.torques) {
            plant.apply(torque, DT);
        }
        self.time += DT;
        while let Some(f) = self.node.poll_transmit() {
            self.sent.push(Message::decode(f.id().raw(), f.data()).unwrap());
        }
    }

    /// One brain period: a sync, then what `command` sends, then the joint ticks.
    fn period(&mut self, command: impl FnOnce(&mut Self)) {
        self.send(Message::Sync(Sync { counter: self.seq as u8 }));
        command(self);
        for _ in 0..BRAIN_TICKS {
            self.tick();
        }
    }

    fn setpoint(&mut self, axis: Axis, mode: Mode, position: f32, torque: f32) {
        self.send(Message::Setpoint(Setpoint {
            dest: Destination::Module(self.node.id()),
            axis,
            mode,
            position: Fixed16::from_si(position).unwrap(),
            speed: Fixed16::ZERO,
            torque: Fixed16::from_si(torque).unwrap(),
        }));
    }

    fn group_torque(&mut self, torque: f32) {
        let mut torques = [None; 4];
        torques[usize::from(ME - 1)] = Some(Fixed16::from_si(torque).unwrap());
        self.send(Message::GroupTorque(GroupTorque { group: GroupIndex::FIRST, torques }));
    }

    fn param(&mut self, axis: Axis, id: u8, op: ParamOp) -> (ParamStatus, f32) {
        self.sent.clear();
        self.send(Message::ParamRequest(ParamRequest {
            dest: Destination::All,
            axis,
            param: ParamId(id),
            op,
        }));
        let f = self.node.poll_transmit().expect("a parameter response");
        match Message::decode(f.id().raw(), f.data()).unwrap() {
            Message::ParamResponse(r) => {
                assert_eq!((r.param, r.axis, r.source.get()), (ParamId(id), axis, ME));
                (r.status, r.value)
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}

#[test]
fn watchdog_turns_torque_off_within_three_brain_periods_and_stays_off() {
    let mut rig = Rig::new();
    rig.period(|r| r.setpoint(Axis::Yaw, Mode::Torque, 0.0, 1.0));
    for _ in 0..20 {
        rig.period(|r| r.group_torque(1.0));
        assert!(rig.torques[0] > 0.5);
    }
    let last_command = rig.time - BRAIN_TICKS as f32 * DT;
    while rig.torques[0] != 0.0 {
        rig.period(|_| {});
        assert!(rig.time - last_command < 1.0);
    }
    // The tick that applied zero torque ended at `rig.time`, or one tick earlier.
    let off_after = rig.time - DT - last_command;
    assert!(
        off_after <= 3.0 * BRAIN_TICKS as f32 * DT + 1e-6,
        "torque off {off_after} s after the last command"
    );
    assert!(rig.node.joint(Axis::Yaw).faults().contains(Fault::CommandTimeout));
    // Stays off: group torques alone do not re-enable it.
    for _ in 0..10 {
        rig.period(|r| r.group_torque(1.0));
        assert_eq!(rig.torques[0], 0.0);
    }
    let heartbeat = rig.sent.iter().rev().find_map(|m| match m {
        Message::Heartbeat(h) => Some(*h),
        _ => None,
    });
    assert_eq!(heartbeat.unwrap().state, NodeState::Stopped);
    // Re-enabled explicitly: clear, then a torque setpoint.
    rig.send(Message::NodeCommand(NodeCommand {
        dest: Destination::All,
        command: BusCommand::ClearFaults(AxisMask::YAW),
    }));
    rig.period(|r| r.setpoint(Axis::Yaw, Mode::Torque, 0.0, 1.0));
    assert!(rig.torques[0] > 0.5);
}

#[test]
fn a_held_position_lives_on_the_brains_sync() {
    let mut rig = Rig::new();
    rig.period(|r| r.setpoint(Axis::Pitch, Mode::Position, 0.2, 0.0));
    for _ in 0..100 {
        rig.period(|_| {});
    }
    assert!(rig.node.joint(Axis::Pitch).faults().is_empty());
    assert!((rig.plants[1].angle - 0.2).abs() < 0.005, "angle {}", rig.plants[1].angle);
    // Without syncs the brain is presumed dead.
    for _ in 0..10 {
        rig.tick();
    }
    assert!(rig.node.joint(Axis::Pitch).faults().contains(Fault::CommandTimeout));
    assert_eq!(rig.torques[1], 0.0);
}

#[test]
fn only_frames_for_this_node_are_handled_and_bad_ones_are_counted() {
    let mut rig = Rig::new();
    rig.tick();
    // Another module's setpoint: ignored, not an error.
    rig.send(Message::Setpoint(Setpoint {
        dest: Destination::Module(ModuleId::new(4).unwrap()),
        axis: Axis::Yaw,
        mode: Mode::Torque,
        position: Fixed16::ZERO,
        speed: Fixed16::ZERO,
        torque: Fixed16::from_si(2.0).unwrap(),
    }));
    rig.tick();
    assert_eq!(rig.node.joint(Axis::Yaw).mode(), Mode::Off);
    assert_eq!(rig.node.counters().rejected, 0);
    // A malformed setpoint for this node (axis 7), and one for another node.
    let id = (5u16 << 6) | u16::from(ME);
    rig.node.on_frame(
        &snake_protocol::ClassicFrame::new(
            snake_protocol::CanId::from_raw(id).unwrap(),
            &[7, 1, 0, 0, 0, 0, 0, 0],
        )
        .unwrap(),
    );
    rig.node.on_frame(
        &snake_protocol::ClassicFrame::new(snake_protocol::CanId::from_raw(id + 1).unwrap(), &[7; 8])
            .unwrap(),
    );
    assert_eq!(rig.node.counters().rejected, 1);
    // A position target beyond the range is refused, not clamped.
    rig.setpoint(Axis::Yaw, Mode::Position, 1.0, 0.0);
    assert_eq!(rig.node.counters().rejected, 2);
    assert_eq!(rig.node.joint(Axis::Yaw).mode(), Mode::Off);
}

#[test]
fn parameters_are_range_checked_and_refusals_keep_the_old_value() {
    let mut rig = Rig::new();
    rig.open_session(5);
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Read), (ParamStatus::Ok, 6.5));
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Write(11.0)), (ParamStatus::OutOfRange, 6.5));
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Write(3.0)), (ParamStatus::Ok, 3.0));
    assert_eq!(rig.param(Axis::Pitch, 0, ParamOp::Read), (ParamStatus::Ok, 6.5));
    assert_eq!(rig.param(Axis::Yaw, 200, ParamOp::Read).0, ParamStatus::UnknownParam);
    // Gmin above Gmax is refused.
    assert_eq!(rig.param(Axis::Yaw, 5, ParamOp::Write(100.0)).0, ParamStatus::Inconsistent);
    // A notch above Nyquist of the 200 Hz loop is refused.
    assert_eq!(rig.param(Axis::Yaw, 20, ParamOp::Write(150.0)), (ParamStatus::Inconsistent, 0.0));
    assert_eq!(rig.param(Axis::Yaw, 20, ParamOp::Write(40.0)), (ParamStatus::Ok, 40.0));
    assert_eq!(rig.node.counters().rejected, 4);
    // The new torque limit is in force.
    rig.period(|r| r.setpoint(Axis::Yaw, Mode::Torque, 0.0, 5.0));
    assert!(rig.torques[0] <= 3.0);
}

#[test]
fn load_defaults_puts_back_the_boot_parameters_of_the_axes_named() {
    let mut rig = Rig::new();
    rig.open_session(5);
    for axis in Axis::ALL {
        assert_eq!(rig.param(*axis, 0, ParamOp::Write(3.0)), (ParamStatus::Ok, 3.0));
    }
    rig.send(Message::NodeCommand(NodeCommand {
        dest: Destination::All,
        command: BusCommand::LoadDefaults(AxisMask::PITCH),
    }));
    assert_eq!(rig.param(Axis::Pitch, 0, ParamOp::Read), (ParamStatus::Ok, 6.5));
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Read), (ParamStatus::Ok, 3.0), "yaw keeps its tuning");
    assert_eq!(*rig.node.joint(Axis::Pitch).config(), JointConfig::default());
    assert!(rig.node.joint(Axis::Pitch).faults().is_empty());
}

#[test]
fn a_parameter_set_applies_all_or_nothing() {
    let mut rig = Rig::new();
    rig.open_session(5);
    let mut buf = [0u8; 256];
    let send_set = |rig: &mut Rig, entries: &[ParamEntry], buf: &mut [u8]| {
        let set = ParamSet { entries: entries.iter().copied().collect() };
        let bytes = transfer::encode_payload(&set, buf).unwrap().to_vec();
        for m in transfer::segments(Destination::Module(rig.node.id()), 1, TransferKind::ParamSet, &bytes) {
            rig.send(m);
        }
    };
    let good = [ParamEntry::new(Axis::Yaw, ParamId(0), 4.0), ParamEntry::new(Axis::Pitch, ParamId(1), 0.5)];
    send_set(&mut rig, &good, &mut buf);
    assert_eq!(rig.node.joint(Axis::Yaw).config().torque_limit, 4.0);
    assert_eq!(rig.node.joint(Axis::Pitch).config().speed_limit, 0.5);
    let bad = [ParamEntry::new(Axis::Yaw, ParamId(0), 5.0), ParamEntry::new(Axis::Pitch, ParamId(1), 50.0)];
    send_set(&mut rig, &bad, &mut buf);
    assert_eq!(rig.node.joint(Axis::Yaw).config().torque_limit, 4.0);
    assert_eq!(rig.node.counters().rejected, 1);
    let acks: Vec<_> = std::iter::from_fn(|| rig.node.poll_transmit())
        .filter_map(|f| match Message::decode(f.id().raw(), f.data()).unwrap() {
            Message::TransferAck(a) => Some(a.status),
            _ => None,
        })
        .collect();
    use snake_protocol::transfer::AckStatus::{Complete, Ready};
    assert_eq!(acks, [Ready, Complete, Ready, Complete]);
}

#[test]
fn states_follow_each_sync_and_faults_are_reported_when_they_change() {
    let mut rig = Rig::new();
    rig.plants[0].angle = 0.1;
    rig.period(|_| {});
    let states: Vec<_> = rig
        .sent
        .iter()
        .filter_map(|m| match m {
            Message::JointState(s) => Some(*s),
            _ => None,
        })
        .collect();
    assert_eq!(states.len(), 2, "one state per joint per sync");
    assert_eq!((states[0].axis, states[1].axis), (Axis::Yaw, Axis::Pitch));
    assert_eq!(states[0].angle.raw(), 1000);
    assert_eq!(states[0].source.get(), ME);
    rig.sent.clear();
    rig.send(Message::EStop(EStop { source: Source::Brain, cause: StopCause::Commanded }));
    rig.tick();
    let reports: Vec<_> = rig
        .sent
        .iter()
        .filter_map(|m| match m {
            Message::Fault(f) => Some(*f),
            _ => None,
        })
        .collect();
    assert_eq!(reports.len(), 2);
    assert!(reports.iter().all(|r| r.faults.contains(Fault::EmergencyStop)));
    rig.sent.clear();
    rig.tick();
    assert!(!rig.sent.iter().any(|m| matches!(m, Message::Fault(_))), "reported once, not every tick");
    // After an emergency stop no setpoint moves the joint.
    rig.period(|r| r.setpoint(Axis::Yaw, Mode::Torque, 0.0, 2.0));
    assert_eq!(rig.torques, [0.0, 0.0]);
}

/// Ticks after each sync on which the node sent its joint states, one list per period of `ticks`.
fn state_ticks(rig: &mut Rig, periods: &[usize]) -> Vec<Vec<usize>> {
    periods
        .iter()
        .map(|ticks| {
            rig.send(Message::Sync(Sync { counter: 0 }));
            (1..=*ticks)
                .filter(|_| {
                    rig.sent.clear();
                    rig.tick();
                    let states = rig.sent.iter().filter(|m| matches!(m, Message::JointState(_))).count();
                    assert!(states == 0 || states == 2, "both joints at once");
                    states == 2
                })
                .collect()
        })
        .collect()
}

#[test]
fn states_go_out_the_lead_before_the_next_sync_once_the_period_is_known() {
    let mut rig = Rig::new();
    let lead = crate::STATE_LEAD_TICKS as usize;
    // The first period's length is not known yet: on the sync. Then at 10 - lead.
    let sent = state_ticks(&mut rig, &[10, 10, 10]);
    assert_eq!(sent, [vec![1], vec![10 - lead], vec![10 - lead]]);
    // A late sync: the states went out on time, nothing more. The next period is learnt as 14.
    assert_eq!(state_ticks(&mut rig, &[14, 14]), [vec![10 - lead], vec![14 - lead]]);
    // Syncs come early, before the slot: the period's states go out on the next sync, and the next
    // period's at the slot learnt from it.
    assert_eq!(state_ticks(&mut rig, &[5, 5, 5]), [vec![], vec![1, 5 - lead], vec![5 - lead]]);
}

#[test]
fn the_gait_axis_can_be_swapped_at_run_time() {
    let mut rig = Rig::new();
    rig.period(|r| {
        r.setpoint(Axis::Pitch, Mode::Torque, 0.0, 0.0);
        r.send(Message::NodeCommand(NodeCommand {
            dest: Destination::Module(r.node.id()),
            command: BusCommand::SetGaitAxis(Axis::Pitch),
        }));
    });
    rig.period(|r| r.group_torque(1.5));
    assert_eq!(rig.torques[0], 0.0);
    assert!(rig.torques[1] > 1.0, "{:?}", rig.torques);
}

#[test]
fn configuration_without_a_session_is_refused_and_counted_while_reads_and_stops_stay_open() {
    let mut rig = Rig::new();
    let refused = (ParamStatus::Unauthorized, 6.5);
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Write(3.0)), refused, "the old value stands");
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Read), (ParamStatus::Ok, 6.5), "reads need no session");
    let set = ParamSet { entries: [ParamEntry::new(Axis::Yaw, ParamId(0), 4.0)].into_iter().collect() };
    let mut buf = [0u8; 64];
    let bytes = transfer::encode_payload(&set, &mut buf).unwrap().to_vec();
    for m in transfer::segments(Destination::Module(rig.node.id()), 1, TransferKind::ParamSet, &bytes) {
        rig.send(m);
    }
    rig.send(Message::NodeCommand(NodeCommand {
        dest: Destination::All,
        command: BusCommand::LoadDefaults(AxisMask::BOTH),
    }));
    assert_eq!(rig.node.joint(Axis::Yaw).config().torque_limit, 6.5);
    assert_eq!(rig.node.counters().rejected, 3, "the write, the parameter set and LoadDefaults");

    // Stopping needs no session: anyone can stop the robot.
    rig.period(|r| r.setpoint(Axis::Yaw, Mode::Torque, 0.0, 1.0));
    rig.send(Message::EStop(EStop {
        source: Source::Module(ModuleId::new(9).unwrap()),
        cause: StopCause::Commanded,
    }));
    assert!(rig.node.joint(Axis::Yaw).faults().contains(Fault::EmergencyStop));

    // A session opens the writes, and its end closes them again.
    rig.open_session(1);
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Write(3.0)), (ParamStatus::Ok, 3.0));
    for _ in 0..(1.0 / DT) as usize {
        rig.tick();
    }
    assert_eq!(rig.param(Axis::Yaw, 0, ParamOp::Write(4.0)), (ParamStatus::Unauthorized, 3.0));
}
