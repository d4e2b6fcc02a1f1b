//! The robot-bus messages and their codec.
//!
//! [`Message::decode`] is total: any identifier and any data bytes give a message or a
//! [`DecodeError`]. Decoding is canonical: reserved bytes must be zero, enumerations must hold a known
//! code and floats must be finite, so every accepted frame re-encodes to exactly the same bytes.

use crate::DecodeError;
use crate::auth::Auth;
use crate::enums::{Axis, AxisMask, Mode, NodeState, StopCause};
use crate::fault::{FaultSet, LimitSet, pack_flags, unpack_flags};
use crate::frame::ClassicFrame;
use crate::id::{CanId, Destination, Function, ModuleId, Source};
use crate::transfer::{TransferAck, TransferControl, TransferData};
use crate::units::{Angle, Position, Roll, Speed, Torque, Velocity};
use crate::wire::{Reader, Writer};

/// Modules covered by one [`GroupTorque`] frame.
pub const GROUP_SIZE: usize = 4;

/// Index of a group torque frame, 0..=15: group `g` covers modules `4g + 1 ..= 4g + 4`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GroupIndex(u8);

impl GroupIndex {
    /// Group 0: modules 1..=4.
    pub const FIRST: Self = Self(0);
    /// Highest group index: groups 0..=15 cover modules 1..=64.
    pub const MAX: u8 = 15;

    /// Group `index`; `None` above [`GroupIndex::MAX`].
    pub const fn new(index: u8) -> Option<Self> {
        if index > Self::MAX { None } else { Some(Self(index)) }
    }

    /// The group holding `module`.
    pub const fn of(module: ModuleId) -> Self {
        Self(module.index() as u8 / GROUP_SIZE as u8)
    }

    /// The index.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// The first module of the group.
    pub const fn first_module(self) -> u8 {
        self.0 * GROUP_SIZE as u8 + 1
    }
}
/// Wire value of an unused slot in a group torque frame.
const NO_TORQUE: i16 = i16::MIN;

/// Emergency stop: every module turns torque off and latches [`Fault::EmergencyStop`](crate::Fault).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EStop {
    /// Who sent it.
    pub source: Source,
    /// Why.
    pub cause: StopCause,
}

/// A joint's latched faults, sent when they change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultReport {
    /// The reporting module.
    pub source: ModuleId,
    /// The joint.
    pub axis: Axis,
    /// Every latched fault of that joint.
    pub faults: FaultSet,
}

/// Start of a control period. Nodes publish their state when they see it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sync {
    /// Period counter, wrapping.
    pub counter: u8,
}

/// Gait-axis torque commands for modules `4 * group + 1 ..= 4 * group + 4`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GroupTorque {
    /// Which four modules.
    pub group: GroupIndex,
    /// One torque per module of the group; `None` leaves that module without a command.
    pub torques: [Option<Torque>; GROUP_SIZE],
}

impl GroupTorque {
    /// The torque for `module`, if this frame carries one.
    pub fn torque_for(&self, module: ModuleId) -> Option<Torque> {
        let slot = module.get().checked_sub(self.group.first_module())?;
        self.torques.get(usize::from(slot)).copied().flatten()
    }
}

/// Administrative commands to a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Turn the axes off (mode Off).
    Stop(AxisMask),
    /// Clear the axes' latched faults, including a watchdog timeout; they stay Off until commanded.
    ClearFaults(AxisMask),
    /// Choose which physical joint the group torque commands drive (axis-role swap when rolled).
    SetGaitAxis(Axis),
    /// Put the axes' parameters back to the ones the node booted with (a posture's tuning undone).
    LoadDefaults(AxisMask),
}

/// An administrative command for one node or all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeCommand {
    /// Addressee.
    pub dest: Destination,
    /// What to do.
    pub command: Command,
}

/// Mode and setpoint of one joint. Which fields are used depends on `mode`:
/// Position uses `position` as the target, `speed` as the shaper's speed limit (0 = configured limit)
/// and `torque` as feed-forward; Speed uses `speed` and `torque` (feed-forward); Torque uses `torque`;
/// Off uses none, and they must be zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Setpoint {
    /// Addressee.
    pub dest: Destination,
    /// The joint.
    pub axis: Axis,
    /// Requested mode.
    pub mode: Mode,
    /// Target angle.
    pub position: Angle,
    /// Target speed, or speed limit in Position mode.
    pub speed: Speed,
    /// Torque command or feed-forward.
    pub torque: Torque,
}

/// State of one joint, published every control period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointState {
    /// The reporting module.
    pub source: ModuleId,
    /// The joint (carried in the function code).
    pub axis: Axis,
    /// Measured angle.
    pub angle: Angle,
    /// Measured speed.
    pub speed: Speed,
    /// Torque applied this period, after limiting.
    pub torque: Torque,
    /// Latched faults.
    pub faults: FaultSet,
    /// Limiters active this period.
    pub limits: LimitSet,
}

/// One module's motion in the commanded frame (x along the commanded direction), from the estimator
/// (motion capture on a real robot, host-sim here).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyState {
    /// The module described.
    pub module: ModuleId,
    /// Lateral position p_y, off the commanded line.
    pub lateral: Position,
    /// Velocity along the commanded direction, v_x.
    pub vx: Velocity,
    /// Velocity across it, v_y.
    pub vy: Velocity,
    /// Whether the module touches the ground.
    pub contact: bool,
    /// Its roll about its own long axis: 0 upright (yaw joint axis vertical), +π/2 rolled onto its
    /// right side (the pitch joint's axis vertical).
    pub roll: Roll,
}

/// Liveness and error counters of a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heartbeat {
    /// The node.
    pub source: Source,
    /// Life-cycle state.
    pub state: NodeState,
    /// Modes of the yaw and pitch joints.
    pub modes: [Mode; 2],
    /// Seconds since boot, wrapping.
    pub uptime_s: u16,
    /// Frames addressed to the node that it refused, saturating.
    pub rejected: u16,
    /// Bus errors (transmit failures, overruns), saturating.
    pub bus_errors: u16,
}

/// Identifier of a parameter; the register table lives with the firmware that owns the value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ParamId(pub u8);

/// Read or write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamOp {
    /// Ask for the current value.
    Read,
    /// Set a new value, kept only if it passes the range check.
    Write(f32),
}

/// A parameter read or write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamRequest {
    /// Addressee.
    pub dest: Destination,
    /// The joint the parameter belongs to.
    pub axis: Axis,
    /// Which parameter.
    pub param: ParamId,
    /// What to do.
    pub op: ParamOp,
}

crate::enums::wire_enum!(
    /// Outcome of a parameter request.
    ParamStatus, "status" {
        /// Done; `value` is the value now in force.
        Ok = 0,
        /// No parameter has this id.
        UnknownParam = 1,
        /// The value is outside the parameter's range; the old value is kept.
        OutOfRange = 2,
        /// The parameter cannot be written.
        ReadOnly = 3,
        /// The value is in range but inconsistent with another parameter; the old value is kept.
        Inconsistent = 4,
        /// A write with no configuration session open (`auth`); the old value is kept.
        Unauthorized = 5,
    }
);

/// The answer to a [`ParamRequest`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamResponse {
    /// The answering node.
    pub source: ModuleId,
    /// The joint.
    pub axis: Axis,
    /// Which parameter.
    pub param: ParamId,
    /// Whether the request was a write.
    pub write: bool,
    /// Outcome.
    pub status: ParamStatus,
    /// The value in force after the request.
    pub value: f32,
}

/// Every message of the robot bus.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)]
pub enum Message {
    EStop(EStop),
    Fault(FaultReport),
    Sync(Sync),
    GroupTorque(GroupTorque),
    NodeCommand(NodeCommand),
    Setpoint(Setpoint),
    JointState(JointState),
    BodyState(BodyState),
    Heartbeat(Heartbeat),
    ParamRequest(ParamRequest),
    ParamResponse(ParamResponse),
    TransferControl(TransferControl),
    TransferData(TransferData),
    TransferAck(TransferAck),
    Auth(Auth),
}

impl Message {
    /// Decodes a robot-bus frame with identifier `id` and `data`.
    pub fn decode(id: u16, data: &[u8]) -> Result<Message, DecodeError> {
        let id = CanId::from_raw(id)?;
        let node = id.node();
        let module = || ModuleId::from_node_field(node);
        Ok(match Function::from_code(id.function_code())? {
            Function::EStop => {
                let mut r = Reader::new(data, 1, 1)?;
                let cause = StopCause::from_code(r.u8()?)?;
                Message::EStop(EStop { source: Source::from_node_field(node), cause })
            }
            Function::Fault => {
                let mut r = Reader::new(data, 3, 3)?;
                let axis = Axis::from_code(r.u8()?)?;
                let faults = fault_set(r.u16()?)?;
                Message::Fault(FaultReport { source: module()?, axis, faults })
            }
            Function::Sync => {
                if node != 0 {
                    return Err(DecodeError::BadNode(node));
                }
                let mut r = Reader::new(data, 1, 1)?;
                Message::Sync(Sync { counter: r.u8()? })
            }
            Function::GroupTorque => {
                let group = GroupIndex::new(node).ok_or(DecodeError::BadNode(node))?;
                let mut r = Reader::new(data, 8, 8)?;
                let mut torques = [None; GROUP_SIZE];
                for t in &mut torques {
                    let raw = r.i16()?;
                    *t = (raw != NO_TORQUE).then_some(Torque::from_raw(raw));
                }
                Message::GroupTorque(GroupTorque { group, torques })
            }
            Function::NodeCommand => {
                let mut r = Reader::new(data, 2, 2)?;
                let (code, arg) = (r.u8()?, r.u8()?);
                let command = match code {
                    1 => Command::Stop(AxisMask::from_code(arg)?),
                    2 => Command::ClearFaults(AxisMask::from_code(arg)?),
                    3 => Command::SetGaitAxis(Axis::from_code(arg)?),
                    4 => Command::LoadDefaults(AxisMask::from_code(arg)?),
                    other => {
                        return Err(DecodeError::BadValue { field: "command", value: other.into() });
                    }
                };
                Message::NodeCommand(NodeCommand { dest: Destination::from_node_field(node), command })
            }
            Function::Setpoint => {
                let mut r = Reader::new(data, 8, 8)?;
                let axis = Axis::from_code(r.u8()?)?;
                let mode = Mode::from_code(r.u8()?)?;
                let position = Angle::from_raw(r.i16()?);
                let speed = Speed::from_raw(r.i16()?);
                let torque = Torque::from_raw(r.i16()?);
                if mode == Mode::Off && (position, speed, torque) != (Angle::ZERO, Speed::ZERO, Torque::ZERO)
                {
                    return Err(DecodeError::Reserved);
                }
                let dest = Destination::from_node_field(node);
                Message::Setpoint(Setpoint { dest, axis, mode, position, speed, torque })
            }
            f @ (Function::JointStateYaw | Function::JointStatePitch) => {
                let axis = if f == Function::JointStateYaw { Axis::Yaw } else { Axis::Pitch };
                let mut r = Reader::new(data, 8, 8)?;
                let angle = Angle::from_raw(r.i16()?);
                let speed = Speed::from_raw(r.i16()?);
                let torque = Torque::from_raw(r.i16()?);
                let flags = r.u16()?;
                let (faults, limits) = unpack_flags(flags)
                    .ok_or(DecodeError::BadValue { field: "flags", value: flags.into() })?;
                Message::JointState(JointState {
                    source: module()?,
                    axis,
                    angle,
                    speed,
                    torque,
                    faults,
                    limits,
                })
            }
            Function::BodyState => {
                let mut r = Reader::new(data, 8, 8)?;
                let lateral = Position::from_raw(r.i16()?);
                let vx = Velocity::from_raw(r.i16()?);
                let vy = Velocity::from_raw(r.i16()?);
                let contact = match r.u8()? {
                    0 => false,
                    1 => true,
                    other => return Err(DecodeError::BadValue { field: "contact", value: other.into() }),
                };
                let roll = Roll::from_raw(r.u8()? as i8);
                Message::BodyState(BodyState { module: module()?, lateral, vx, vy, contact, roll })
            }
            Function::Heartbeat => {
                let mut r = Reader::new(data, 8, 8)?;
                let state = NodeState::from_code(r.u8()?)?;
                let modes = r.u8()?;
                let modes = [Mode::from_code(modes & 0x0F)?, Mode::from_code(modes >> 4)?];
                Message::Heartbeat(Heartbeat {
                    source: Source::from_node_field(node),
                    state,
                    modes,
                    uptime_s: r.u16()?,
                    rejected: r.u16()?,
                    bus_errors: r.u16()?,
                })
            }
            Function::ParamRequest => {
                let mut r = Reader::new(data, 3, 7)?;
                let op = r.u8()?;
                let axis = Axis::from_code(r.u8()?)?;
                let param = ParamId(r.u8()?);
                let op = match (op, r.remaining()) {
                    (0, 0) => ParamOp::Read,
                    (1, 4) => ParamOp::Write(r.f32()?),
                    (0, _) => return Err(DecodeError::BadLength { min: 3, max: 3, got: data.len() }),
                    (1, _) => return Err(DecodeError::BadLength { min: 7, max: 7, got: data.len() }),
                    (other, _) => return Err(DecodeError::BadValue { field: "op", value: other.into() }),
                };
                Message::ParamRequest(ParamRequest {
                    dest: Destination::from_node_field(node),
                    axis,
                    param,
                    op,
                })
            }
            Function::ParamResponse => {
                let mut r = Reader::new(data, 8, 8)?;
                let write = match r.u8()? {
                    0 => false,
                    1 => true,
                    other => return Err(DecodeError::BadValue { field: "op", value: other.into() }),
                };
                let status = ParamStatus::from_code(r.u8()?)?;
                let axis = Axis::from_code(r.u8()?)?;
                let param = ParamId(r.u8()?);
                let value = r.f32()?;
                Message::ParamResponse(ParamResponse { source: module()?, axis, param, write, status, value })
            }
            Function::TransferControl => {
                Message::TransferControl(TransferControl::parse(Destination::from_node_field(node), data)?)
            }
            Function::TransferData => {
                Message::TransferData(TransferData::parse(Destination::from_node_field(node), data)?)
            }
            Function::TransferAck => {
                Message::TransferAck(TransferAck::parse(Source::from_node_field(node), data)?)
            }
            Function::Auth => Message::Auth(Auth::parse(module()?, data)?),
            Function::PlantSensor | Function::PlantActuator => return Err(DecodeError::WrongBus),
        })
    }

    /// The frame that carries this message.
    pub fn encode(&self) -> ClassicFrame {
        let mut w = Writer::<8>::new();
        let (function, node) = match self {
            Message::EStop(m) => {
                w.u8(m.cause as u8);
                (Function::EStop, m.source.node_field())
            }
            Message::Fault(m) => {
                w.u8(m.axis as u8).u16(m.faults.bits());
                (Function::Fault, m.source.get())
            }
            Message::Sync(m) => {
                w.u8(m.counter);
                (Function::Sync, 0)
            }
            Message::GroupTorque(m) => {
                for t in m.torques {
                    w.i16(t.map_or(NO_TORQUE, Torque::raw));
                }
                (Function::GroupTorque, m.group.get())
            }
            Message::NodeCommand(m) => {
                match m.command {
                    Command::Stop(axes) => w.u8(1).u8(axes.bits()),
                    Command::ClearFaults(axes) => w.u8(2).u8(axes.bits()),
                    Command::SetGaitAxis(axis) => w.u8(3).u8(axis as u8),
                    Command::LoadDefaults(axes) => w.u8(4).u8(axes.bits()),
                };
                (Function::NodeCommand, m.dest.node_field())
            }
            Message::Setpoint(m) => {
                w.u8(m.axis as u8).u8(m.mode as u8);
                w.i16(m.position.raw()).i16(m.speed.raw()).i16(m.torque.raw());
                (Function::Setpoint, m.dest.node_field())
            }
            Message::JointState(m) => {
                w.i16(m.angle.raw()).i16(m.speed.raw()).i16(m.torque.raw());
                w.u16(pack_flags(m.faults, m.limits));
                let f = match m.axis {
                    Axis::Yaw => Function::JointStateYaw,
                    Axis::Pitch => Function::JointStatePitch,
                };
                (f, m.source.get())
            }
            Message::BodyState(m) => {
                w.i16(m.lateral.raw())
                    .i16(m.vx.raw())
                    .i16(m.vy.raw())
                    .u8(m.contact.into())
                    .u8(m.roll.raw() as u8);
                (Function::BodyState, m.module.get())
            }
            Message::Heartbeat(m) => {
                w.u8(m.state as u8).u8(m.modes[0] as u8 | (m.modes[1] as u8) << 4);
                w.u16(m.uptime_s).u16(m.rejected).u16(m.bus_errors);
                (Function::Heartbeat, m.source.node_field())
            }
            Message::ParamRequest(m) => {
                match m.op {
                    ParamOp::Read => w.u8(0).u8(m.axis as u8).u8(m.param.0),
                    ParamOp::Write(v) => w.u8(1).u8(m.axis as u8).u8(m.param.0).f32(v),
                };
                (Function::ParamRequest, m.dest.node_field())
            }
            Message::ParamResponse(m) => {
                w.u8(m.write.into()).u8(m.status as u8).u8(m.axis as u8).u8(m.param.0).f32(m.value);
                (Function::ParamResponse, m.source.get())
            }
            Message::TransferControl(m) => {
                m.emit(&mut w);
                (Function::TransferControl, m.dest().node_field())
            }
            Message::TransferData(m) => {
                m.emit(&mut w);
                (Function::TransferData, m.dest.node_field())
            }
            Message::TransferAck(m) => {
                m.emit(&mut w);
                (Function::TransferAck, m.source.node_field())
            }
            Message::Auth(m) => {
                m.emit(&mut w);
                (Function::Auth, m.module.get())
            }
        };
        frame(function, node, w)
    }
}

fn fault_set(bits: u16) -> Result<FaultSet, DecodeError> {
    FaultSet::from_bits(bits).ok_or(DecodeError::BadValue { field: "faults", value: bits.into() })
}

fn frame(function: Function, node: u8, payload: Writer<8>) -> ClassicFrame {
    payload.into_frame(CanId::masked(function, node))
}
