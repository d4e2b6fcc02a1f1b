//! The module node: both joints of one module behind the robot bus and the plant link.
//!
//! Sans-IO, in the style of quinn-proto: the port hands in frames ([`Node::on_frame`]) and, each
//! control tick, both joints' plain readings ([`Node::tick`], which returns their torques), and
//! drains what to send with [`Node::poll_transmit`]. Where the readings come from (an encoder on the
//! MCU, a plant-link frame in the SIL) is the port's business. The node handles frames addressed to it or to all, validates every field,
//! and counts what it refuses. It publishes both joint states once per sync period, timed to reach
//! the brain just before its next sync, a heartbeat on a timer, and a fault frame whenever a joint's
//! latched faults change.

use snake_protocol::auth::{Auth, ModuleSecret};
use snake_protocol::transfer::{self, ParamSet, Reassembler, TransferKind};
use snake_protocol::units::Fixed16;
use snake_protocol::{
    Axis, CanId, ClassicFrame, Command as BusCommand, Destination, EStop, Fault, FaultReport, FaultSet,
    Function, GroupIndex, GroupTorque, Heartbeat, JointState, Message, Mode, ModuleId, NodeCommand,
    NodeState, ParamOp, ParamRequest, ParamResponse, ParamStatus, Setpoint, Source, TxQueue,
};

use crate::config::{JointConfig, ParamError};
use crate::joint::{Command, Joint, Sensor};
use crate::session::Session;

/// Frames the node can hold for sending.
pub const TX_QUEUE: usize = 32;
/// Largest parameter-set transfer, bytes.
pub const PARAM_SET_BYTES: usize = 512;
/// Ticks before the next sync is due at which the node sends its joint states.
///
/// The brain builds its observation at its sync, so a state sent when the sync arrives is a whole
/// period old when it is used (19 ms at 50 Hz), where the policy was trained on states of the control
/// step itself. Sent on the last tick, the states queue behind the frames that open the period and miss
/// it; one tick earlier they arrive in time (docs/sil.md has the measurements).
pub const STATE_LEAD_TICKS: u32 = 1;

/// How a node runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeConfig {
    /// The module's id.
    pub id: ModuleId,
    /// Control period, s: one tick per sensor frame.
    pub dt: f32,
    /// Heartbeat period, s.
    pub heartbeat_s: f32,
    /// The module's configuration secret (`snake_protocol::auth`, provisioned like the id).
    pub secret: ModuleSecret,
    /// Different on every boot (a hardware random number, or a boot counter): it keeps the
    /// session challenges of one boot from ever coming back in another.
    pub boot_salt: u64,
}

/// What the node has refused or lost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Frames for this node that failed to decode or carried values it cannot take.
    pub rejected: u16,
    /// Frames it could not queue for sending (saturating at `u16::MAX`).
    pub tx_dropped: u16,
}

/// One joint and the node's bookkeeping for it.
#[derive(Debug)]
struct Channel {
    joint: Joint,
    /// Ticks since the last valid command.
    since_command: u32,
    /// Faults last reported on the bus.
    reported: FaultSet,
}

/// A module node.
#[derive(Debug)]
pub struct Node {
    config: NodeConfig,
    /// The joints' configuration at boot: what `LoadDefaults` puts back.
    defaults: JointConfig,
    yaw: Channel,
    pitch: Channel,
    gait: Axis,
    state_due: bool,
    /// When this period's states go out.
    timing: StateTiming,
    ticks: u32,
    heartbeat_elapsed: f32,
    counters: Counters,
    tx: TxQueue<TX_QUEUE>,
    transfer: Reassembler<PARAM_SET_BYTES>,
    session: Session,
}

impl Node {
    /// A node whose two joints start Off with `joint` as their configuration.
    pub fn new(config: NodeConfig, joint: JointConfig) -> Self {
        Self {
            config,
            defaults: joint,
            yaw: Channel { joint: Joint::new(joint, config.dt), since_command: 0, reported: FaultSet::EMPTY },
            pitch: Channel {
                joint: Joint::new(joint, config.dt),
                since_command: 0,
                reported: FaultSet::EMPTY,
            },
            gait: Axis::Yaw,
            state_due: false,
            timing: StateTiming::default(),
            ticks: 0,
            heartbeat_elapsed: 0.0,
            counters: Counters::default(),
            tx: TxQueue::new(),
            transfer: Reassembler::new(Source::Module(config.id), &[TransferKind::ParamSet]),
            session: Session::new(config.id, config.secret, config.boot_salt),
        }
    }

    /// The module's id.
    pub fn id(&self) -> ModuleId {
        self.config.id
    }

    /// One joint.
    pub fn joint(&self, axis: Axis) -> &Joint {
        &self.channel(axis).joint
    }

    fn joint_mut(&mut self, axis: Axis) -> &mut Joint {
        &mut self.channel_mut(axis).joint
    }

    fn channel(&self, axis: Axis) -> &Channel {
        match axis {
            Axis::Yaw => &self.yaw,
            Axis::Pitch => &self.pitch,
        }
    }

    fn channel_mut(&mut self, axis: Axis) -> &mut Channel {
        match axis {
            Axis::Yaw => &mut self.yaw,
            Axis::Pitch => &mut self.pitch,
        }
    }

    fn channels_mut(&mut self) -> [&mut Channel; 2] {
        [&mut self.yaw, &mut self.pitch]
    }

    /// The joint the group torque commands drive.
    pub fn gait_axis(&self) -> Axis {
        self.gait
    }

    /// What the node refused or lost.
    pub fn counters(&self) -> Counters {
        Counters { tx_dropped: u16::try_from(self.tx.dropped()).unwrap_or(u16::MAX), ..self.counters }
    }

    /// The next frame to send, oldest first.
    #[must_use]
    pub fn poll_transmit(&mut self) -> Option<ClassicFrame> {
        self.tx.pop()
    }

    /// Handles one frame from the robot bus.
    pub fn on_frame(&mut self, frame: &ClassicFrame) {
        match Message::decode(frame.id().raw(), frame.data()) {
            Ok(msg) => self.on_message(msg),
            Err(_) if self.addressed_to_me(frame.id()) => self.reject(),
            Err(_) => {}
        }
    }

    /// Whether a frame with this id is one this node would act on.
    fn addressed_to_me(&self, id: CanId) -> bool {
        let node = id.node();
        match Function::from_code(id.function_code()) {
            Ok(Function::EStop | Function::Sync) => true,
            Ok(Function::GroupTorque) => node == GroupIndex::of(self.config.id).get(),
            Ok(
                Function::NodeCommand
                | Function::Setpoint
                | Function::ParamRequest
                | Function::TransferControl
                | Function::TransferData,
            ) => node == 0 || node == self.config.id.get(),
            Ok(Function::Auth) => node == self.config.id.get(),
            _ => false,
        }
    }

    fn reject(&mut self) {
        self.counters.rejected = self.counters.rejected.saturating_add(1);
    }

    fn for_me(&self, dest: Destination) -> bool {
        dest.includes(self.config.id)
    }

    fn on_message(&mut self, msg: Message) {
        match msg {
            Message::EStop(EStop { .. }) => {
                self.channels_mut().into_iter().for_each(|c| c.joint.latch(Fault::EmergencyStop));
            }
            Message::Sync(_) => {
                self.state_due |= self.timing.on_sync();
                // The brain is alive: a held position or speed setpoint stays valid.
                for c in self.channels_mut() {
                    if matches!(c.joint.mode(), Mode::Position | Mode::Speed) {
                        c.since_command = 0;
                    }
                }
            }
            Message::GroupTorque(g) => self.on_group_torque(&g),
            Message::NodeCommand(NodeCommand { dest, command }) if self.for_me(dest) => {
                self.on_command(command)
            }
            Message::Setpoint(s) if self.for_me(s.dest) => self.on_setpoint(&s),
            Message::ParamRequest(r) if self.for_me(r.dest) => self.on_param(&r),
            Message::TransferControl(c) if self.for_me(c.dest()) => {
                let ack = self.transfer.on_control(&c);
                if let Some(ack) = ack {
                    self.send(Message::TransferAck(ack));
                }
                self.apply_transfer();
            }
            Message::TransferData(d) if self.for_me(d.dest) => {
                if let Some(ack) = self.transfer.on_data(&d) {
                    self.send(Message::TransferAck(ack));
                }
            }
            Message::Auth(a) if a.module == self.config.id => {
                if let Some(op) = self.session.on_auth(a.op, self.ticks, self.config.dt) {
                    self.send(Message::Auth(Auth { module: self.config.id, op }));
                }
            }
            // Other nodes' traffic, and frames for other modules.
            _ => {}
        }
    }

    fn on_group_torque(&mut self, g: &GroupTorque) {
        let Some(torque) = g.torque_for(self.config.id) else { return };
        let gait = self.gait;
        // Group torques drive a joint already in Torque mode; enabling takes an explicit setpoint.
        if self.joint(gait).mode() != Mode::Torque {
            return;
        }
        self.command(gait, Command::Torque(torque.to_si()));
    }

    fn on_command(&mut self, command: BusCommand) {
        match command {
            BusCommand::Stop(axes) => {
                for axis in Axis::ALL.iter().filter(|a| axes.contains(**a)) {
                    // Off is always accepted.
                    let _ = self.joint_mut(*axis).command(Command::Off);
                }
            }
            BusCommand::ClearFaults(axes) => {
                for axis in Axis::ALL.iter().filter(|a| axes.contains(**a)) {
                    self.joint_mut(*axis).clear_faults();
                }
            }
            BusCommand::SetGaitAxis(axis) => self.gait = axis,
            BusCommand::LoadDefaults(_) if !self.authorised() => self.reject(),
            BusCommand::LoadDefaults(axes) => {
                let defaults = self.defaults;
                for axis in Axis::ALL.iter().filter(|a| axes.contains(**a)) {
                    self.joint_mut(*axis).reconfigure(defaults);
                }
            }
        }
    }

    fn on_setpoint(&mut self, s: &Setpoint) {
        let speed = s.speed.to_si();
        let feedforward = s.torque.to_si();
        let command = match s.mode {
            Mode::Off => Command::Off,
            Mode::Torque => Command::Torque(feedforward),
            Mode::Speed => Command::Speed { speed, feedforward },
            Mode::Position => Command::Position {
                target: s.position.to_si(),
                speed: (speed > 0.0).then_some(speed),
                feedforward,
            },
        };
        self.command(s.axis, command);
    }

    /// Commands one joint; a valid command feeds its watchdog, a refused one is counted.
    fn command(&mut self, axis: Axis, command: Command) {
        let channel = self.channel_mut(axis);
        match channel.joint.command(command) {
            Ok(()) => channel.since_command = 0,
            Err(_) => self.reject(),
        }
    }

    /// Whether a configuration change is authorised now: a session is open.
    fn authorised(&self) -> bool {
        self.session.authorised(self.ticks)
    }

    fn on_param(&mut self, r: &ParamRequest) {
        if matches!(r.op, ParamOp::Write(_)) && !self.authorised() {
            return self.answer(r, true, Err(ParamError::Unauthorized));
        }
        let joint = self.joint_mut(r.axis);
        let mut config = *joint.config();
        let (write, result) = match r.op {
            ParamOp::Read => (false, config.get(r.param).map(|_| ())),
            ParamOp::Write(v) => (true, config.set(r.param, v)),
        };
        if write && result.is_ok() && !config.notch_fits(1.0 / joint.dt()) {
            return self.answer(r, true, Err(ParamError::Inconsistent));
        }
        if write && result.is_ok() {
            joint.reconfigure(config);
        }
        self.answer(r, write, result);
    }

    fn answer(&mut self, r: &ParamRequest, write: bool, result: Result<(), ParamError>) {
        let status = match result {
            Ok(()) => ParamStatus::Ok,
            Err(ParamError::Unknown) => ParamStatus::UnknownParam,
            Err(ParamError::OutOfRange) => ParamStatus::OutOfRange,
            Err(ParamError::Inconsistent) => ParamStatus::Inconsistent,
            Err(ParamError::Unauthorized) => ParamStatus::Unauthorized,
        };
        if status != ParamStatus::Ok {
            self.reject();
        }
        let value = self.joint(r.axis).config().get(r.param).unwrap_or(0.0);
        let source = self.config.id;
        self.send(Message::ParamResponse(ParamResponse {
            source,
            axis: r.axis,
            param: r.param,
            write,
            status,
            value,
        }));
    }

    /// Applies a completed parameter-set transfer all at once, or not at all.
    fn apply_transfer(&mut self) {
        let Some((TransferKind::ParamSet, bytes)) = self.transfer.completed() else { return };
        if !self.authorised() {
            return self.reject();
        }
        let Ok(set) = transfer::decode_payload::<ParamSet>(bytes) else {
            return self.reject();
        };
        let mut configs = [*self.yaw.joint.config(), *self.pitch.joint.config()];
        for e in &set.entries {
            let ok = Axis::from_code(e.axis)
                .ok()
                .and_then(|axis| configs.get_mut(axis.index()))
                .is_some_and(|c| c.set(snake_protocol::ParamId(e.param), e.value).is_ok());
            if !ok {
                return self.reject();
            }
        }
        let sample_hz = 1.0 / self.config.dt;
        if !configs.iter().all(|c| c.notch_fits(sample_hz)) {
            return self.reject();
        }
        for (channel, config) in self.channels_mut().into_iter().zip(configs) {
            channel.joint.reconfigure(config);
        }
    }

    /// One control tick on the yaw and pitch joints' readings (`None` where an encoder gave
    /// nothing this tick); returns their torques, N m, `[yaw, pitch]`.
    pub fn tick(&mut self, readings: [Option<Sensor>; 2]) -> [f32; 2] {
        let [yaw, pitch] = readings;
        let torques = [self.tick_joint(Axis::Yaw, yaw), self.tick_joint(Axis::Pitch, pitch)];
        self.ticks = self.ticks.wrapping_add(1);
        self.timing.on_tick();
        self.publish();
        torques
    }

    /// The watchdog, then one control tick of one joint.
    fn tick_joint(&mut self, axis: Axis, reading: Option<Sensor>) -> f32 {
        let c = self.channel_mut(axis);
        c.since_command = c.since_command.saturating_add(1);
        let limit = c.joint.config().watchdog_s;
        let timeout_ticks = ((limit / c.joint.dt() + 0.5) as u32).max(1);
        if limit > 0.0 && c.joint.mode() != Mode::Off && c.since_command >= timeout_ticks {
            c.joint.latch(Fault::CommandTimeout);
        }
        c.joint.tick(reading).torque
    }

    fn publish(&mut self) {
        for axis in Axis::ALL {
            let c = self.channel_mut(*axis);
            let faults = c.joint.faults();
            if faults != c.reported {
                c.reported = faults;
                let source = self.config.id;
                self.send(Message::Fault(FaultReport { source, axis: *axis, faults }));
                self.state_due = true;
            }
        }
        // A fault's states, and a late period's, go out at once, besides the period's own.
        if self.timing.take_due() | core::mem::take(&mut self.state_due) {
            for axis in Axis::ALL {
                let state = self.state(*axis);
                self.send(Message::JointState(state));
            }
        }
        self.heartbeat_elapsed += self.config.dt;
        if self.heartbeat_elapsed >= self.config.heartbeat_s {
            self.heartbeat_elapsed = 0.0;
            let hb = self.heartbeat();
            self.send(Message::Heartbeat(hb));
        }
    }

    /// The state frame of one joint.
    pub fn state(&self, axis: Axis) -> JointState {
        let j = self.joint(axis);
        let s = j.sensor();
        JointState {
            source: self.config.id,
            axis,
            angle: Fixed16::saturating_from_si(s.angle).value,
            speed: Fixed16::saturating_from_si(s.speed).value,
            torque: Fixed16::saturating_from_si(j.applied()).value,
            faults: j.faults(),
            limits: j.limits(),
        }
    }

    fn heartbeat(&self) -> Heartbeat {
        let faults = self.yaw.joint.faults().union(self.pitch.joint.faults());
        let stop_only = [Fault::EmergencyStop, Fault::CommandTimeout];
        let state = if faults.is_empty() {
            NodeState::Operational
        } else if faults.iter().all(|f| stop_only.contains(&f)) {
            NodeState::Stopped
        } else {
            NodeState::Faulted
        };
        Heartbeat {
            source: Source::Module(self.config.id),
            state,
            modes: [self.yaw.joint.mode(), self.pitch.joint.mode()],
            uptime_s: (self.ticks as f32 * self.config.dt) as u32 as u16,
            rejected: self.counters.rejected,
            bus_errors: self.counters().tx_dropped,
        }
    }

    fn send(&mut self, msg: Message) {
        self.tx.push(&msg);
    }
}

/// When the joint states of a sync period go out: [`STATE_LEAD_TICKS`] before the next sync is due,
/// with the period learnt from the spacing of the last two syncs. Until the period is known, or when a
/// sync comes before the states went out, they go out on the sync, so every period has its states.
#[derive(Clone, Copy, Debug, Default)]
struct StateTiming {
    /// Ticks since the last sync; `None` before the first.
    since_sync: Option<u32>,
    /// Ticks between the last two syncs; `None` before the second.
    period: Option<u32>,
    /// Whether this period's states went out.
    sent: bool,
    /// Whether they go out on this tick.
    due: bool,
}

impl StateTiming {
    /// A sync arrived; returns whether the last period's states are still to go out.
    fn on_sync(&mut self) -> bool {
        let late = self.since_sync.is_some() && !self.sent;
        let period = self.since_sync;
        // Before the period is known there is no slot: this period's states go out now.
        *self = Self { since_sync: Some(0), period, sent: false, due: period.is_none() };
        late
    }

    fn on_tick(&mut self) {
        self.since_sync = self.since_sync.map(|t| t.saturating_add(1));
        let slot = self.period.and_then(|p| p.checked_sub(STATE_LEAD_TICKS)).filter(|t| *t > 0);
        self.due |= !self.sent && slot.is_some() && slot == self.since_sync;
    }

    /// Whether the states go out now; they count as this period's.
    fn take_due(&mut self) -> bool {
        let due = core::mem::take(&mut self.due);
        self.sent |= due;
        due
    }
}
