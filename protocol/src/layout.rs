//! The robot-bus frame layouts as data: each message's signals with their bits, scales, units and
//! value names.
//!
//! The codec ([`Message`](crate::Message)) reads and writes these frames field by field; this table
//! describes the same bytes for the tools of the CAN world. The DBC database (`snake dbc`) is written
//! from it, [`Message::signals`](crate::Message::signals) names a decoded message's values after it,
//! and the crate's tests check both against the codec for every message, so none of them can drift.
//!
//! All fields are little-endian (DBC byte order `@1`, Intel): `start` is the bit number of a signal's
//! least significant bit, counting from bit 0 of byte 0.

use crate::auth::AuthStatus;
use crate::enums::{Axis, AxisMask, Mode, NodeState, StopCause};
use crate::fault::{Fault, Limit};
use crate::id::Function;
use crate::message::ParamStatus;
use crate::transfer::{AckStatus, TransferKind};
use crate::units::{Meter, MeterPerSec, NewtonMeter, Rad, RadPerSec, Roll, Unit};

/// What the node field of a message's identifier holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeField {
    /// Always 0.
    Zero,
    /// The sender: 0 is the brain, 1..=63 a module.
    Source,
    /// The sending module, 1..=63.
    Module,
    /// The addressee: 0 is every node, 1..=63 one module.
    Destination,
    /// A group of four modules, 0..=15.
    Group,
}

/// Who sends a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sender {
    /// The node its identifier's node field names (0 is the brain).
    Node,
    /// The brain.
    Brain,
    /// The body-state estimator (motion capture on a real robot, host-sim here).
    Estimator,
    /// A tool on the bus: the laptop that uploads a policy or a parameter set.
    Tool,
    /// The brain or the module the node field names, by the frame's selector.
    BrainOrNode,
}

/// How a signal's bits read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// An unsigned integer.
    Unsigned,
    /// A two's complement integer.
    Signed,
    /// An IEEE 754 single (32 bits).
    Float,
}

/// A signal's part in a multiplexed message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mux {
    /// In every frame of the message (if the frame is long enough).
    Always,
    /// The field whose value says which other signals the frame holds.
    Selector,
    /// Only in frames whose selector has this value.
    When(u8),
}

/// One field of a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    /// Name, a C identifier (the DBC's and `snake decode --json`'s).
    pub name: &'static str,
    /// Bit number of the least significant bit.
    pub start: u8,
    /// Width in bits.
    pub bits: u8,
    /// How the bits read.
    pub kind: Kind,
    /// Physical value per count (1 for floats and plain counts).
    pub scale: f64,
    /// Physical unit.
    pub unit: &'static str,
    /// Names of raw values (enumerations, and the markers of scaled fields).
    pub values: &'static [(i32, &'static str)],
    /// Its part in a multiplexed message.
    pub mux: Mux,
    /// What it holds.
    pub comment: &'static str,
}

impl Signal {
    const fn new(name: &'static str, start: u8, bits: u8, kind: Kind, comment: &'static str) -> Self {
        Self { name, start, bits, kind, scale: 1.0, unit: "", values: &[], mux: Mux::Always, comment }
    }

    const fn u8(name: &'static str, byte: u8, comment: &'static str) -> Self {
        Self::new(name, byte * 8, 8, Kind::Unsigned, comment)
    }

    const fn flag(name: &'static str, bit: u8, comment: &'static str) -> Self {
        Self::new(name, bit, 1, Kind::Unsigned, comment)
    }

    /// A 16-bit robot-bus quantity in unit `U` at `byte`.
    const fn fixed16<U: Unit>(name: &'static str, byte: u8, comment: &'static str) -> Self {
        Self {
            scale: 1.0 / U::PER_UNIT_16 as f64,
            unit: U::SYMBOL,
            ..Self::new(name, byte * 8, 16, Kind::Signed, comment)
        }
    }

    const fn named(self, values: &'static [(i32, &'static str)]) -> Self {
        Self { values, ..self }
    }

    const fn unit(self, unit: &'static str) -> Self {
        Self { unit, ..self }
    }

    const fn selector(self) -> Self {
        Self { mux: Mux::Selector, ..self }
    }

    const fn when(self, value: u8) -> Self {
        Self { mux: Mux::When(value), ..self }
    }

    /// Whether a frame of `len` bytes holds the signal's bits.
    pub const fn fits(&self, len: usize) -> bool {
        self.start as usize + self.bits as usize <= len * 8
    }

    /// The smallest and largest physical values the field can hold.
    pub fn range(&self) -> (f64, f64) {
        if let (Some(lo), Some(hi)) = (self.values.first(), self.values.last())
            && self.scale == 1.0
        {
            return (f64::from(lo.0), f64::from(hi.0));
        }
        let counts = (1u64 << self.bits) as f64;
        match self.kind {
            Kind::Unsigned => (0.0, (counts - 1.0) * self.scale),
            Kind::Signed => (-counts / 2.0 * self.scale, (counts / 2.0 - 1.0) * self.scale),
            Kind::Float => (f64::from(f32::MIN), f64::from(f32::MAX)),
        }
    }
}

/// One message of the robot bus: its identifiers' function and node field, and its frames' signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// The function code.
    pub function: Function,
    /// Name, a C identifier.
    pub name: &'static str,
    /// What the node field holds.
    pub node: NodeField,
    /// Who sends it.
    pub sender: Sender,
    /// Shortest frame, bytes.
    pub min_len: u8,
    /// Longest frame, bytes.
    pub len: u8,
    /// The fields.
    pub signals: &'static [Signal],
    /// What the message does, and what a DBC cannot say about it.
    pub comment: &'static str,
}

impl Layout {
    /// The layout of `function`'s frames; `None` for the plant link's.
    pub fn of(function: Function) -> Option<&'static Layout> {
        LAYOUTS.iter().find(|l| l.function == function)
    }

    /// The signals a frame of `len` bytes holds when its selector (if the message has one) is
    /// `selector`.
    pub fn present(&self, len: usize, selector: Option<u8>) -> impl Iterator<Item = &'static Signal> {
        self.signals.iter().filter(move |s| {
            s.fits(len)
                && match s.mux {
                    Mux::Always | Mux::Selector => true,
                    Mux::When(v) => selector == Some(v),
                }
        })
    }

    /// The node fields this message uses on a robot of `modules` modules, in order.
    pub fn nodes(&self, modules: u8) -> core::ops::RangeInclusive<u8> {
        match self.node {
            NodeField::Zero => 0..=0,
            NodeField::Source | NodeField::Destination => 0..=modules,
            NodeField::Module => 1..=modules,
            NodeField::Group => 0..=modules.saturating_sub(1) / crate::GROUP_SIZE as u8,
        }
    }

    /// The name of the frames with node field `node`: `JointStateYaw_M3`, `Heartbeat_Brain`,
    /// `Setpoint_All`, `GroupTorque_G1`, `Sync`.
    pub const fn frame_name(&'static self, node: u8) -> FrameName {
        FrameName { layout: self, node }
    }
}

/// The name of one identifier's frames ([`Layout::frame_name`]).
#[derive(Clone, Copy, Debug)]
pub struct FrameName {
    layout: &'static Layout,
    node: u8,
}

impl core::fmt::Display for FrameName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let name = self.layout.name;
        match (self.layout.node, self.node) {
            (NodeField::Zero, _) => f.write_str(name),
            (NodeField::Source, 0) => write!(f, "{name}_Brain"),
            (NodeField::Destination, 0) => write!(f, "{name}_All"),
            (NodeField::Group, g) => write!(f, "{name}_G{g}"),
            (_, m) => write!(f, "{name}_M{m}"),
        }
    }
}

const NO_COMMAND: &[(i32, &str)] = &[(i16::MIN as i32, "NoCommand")];
const BOOL: &[(i32, &str)] = &[(0, "False"), (1, "True")];

const fn fault(fault: Fault, byte: u8) -> Signal {
    Signal::flag(fault.name(), byte * 8 + fault as u8, "latched fault (docs/faults.md)")
}

const fn limit(limit: Limit, byte: u8) -> Signal {
    Signal::flag(limit.name(), byte * 8 + 4 + limit as u8, "limiter active this period")
}

/// The fault flags of a 16-bit word at `byte`: each fault's bit is its number.
macro_rules! faults_at {
    ($byte:literal) => {
        [
            fault(Fault::Stuck, $byte),
            fault(Fault::Unpowered, $byte),
            fault(Fault::OutOfRange, $byte),
            fault(Fault::OverSpeed, $byte),
            fault(Fault::SensorInvalid, $byte),
            fault(Fault::CommandTimeout, $byte),
            fault(Fault::BadParameter, $byte),
            fault(Fault::BusError, $byte),
            fault(Fault::NonFinite, $byte),
            fault(Fault::EmergencyStop, $byte),
        ]
    };
}

const AXIS: &str = "the joint";

const FAULT: [Signal; 11] = {
    let [f0, f1, f2, f3, f4, f5, f6, f7, f8, f9] = faults_at!(1);
    [Signal::u8("axis", 0, AXIS).named(Axis::NAMES), f0, f1, f2, f3, f4, f5, f6, f7, f8, f9]
};

const JOINT_STATE: [Signal; 16] = {
    let [f0, f1, f2, f3, f4, f5, f6, f7, f8, f9] = faults_at!(6);
    [
        Signal::fixed16::<Rad>("angle", 0, "measured angle"),
        Signal::fixed16::<RadPerSec>("speed", 2, "measured speed"),
        Signal::fixed16::<NewtonMeter>("torque", 4, "torque applied this period, after limiting"),
        f0,
        f1,
        f2,
        f3,
        f4,
        f5,
        f6,
        f7,
        f8,
        f9,
        // The limiting flags are bits 12..=14 of the word at byte 6: bits 4..=6 of byte 7.
        limit(Limit::Torque, 7),
        limit(Limit::Speed, 7),
        limit(Limit::Range, 7),
    ]
};

const GROUP_TORQUE: [Signal; 4] = {
    const fn slot(name: &'static str, k: u8) -> Signal {
        Signal::fixed16::<NewtonMeter>(name, 2 * k, "gait-axis torque for module 4 * group + 1 + slot")
            .named(NO_COMMAND)
    }
    [slot("torque_0", 0), slot("torque_1", 1), slot("torque_2", 2), slot("torque_3", 3)]
};

const AXES: &str = "the joints it applies to";

/// The signal that names a parameter. Its values are the firmware's register table, which lives with
/// the firmware ([`ParamId`](crate::ParamId)): the DBC writer is given their names.
pub const PARAM: &str = "param";

/// Every robot-bus message, in function-code order.
pub const LAYOUTS: &[Layout] = &[
    Layout {
        function: Function::EStop,
        name: "EStop",
        node: NodeField::Source,
        sender: Sender::Node,
        min_len: 1,
        len: 1,
        signals: &[Signal::u8("cause", 0, "why the stop was sent").named(StopCause::NAMES)],
        comment: "Emergency stop: every module turns torque off and latches EmergencyStop.",
    },
    Layout {
        function: Function::Fault,
        name: "Fault",
        node: NodeField::Module,
        sender: Sender::Node,
        min_len: 3,
        len: 3,
        signals: &FAULT,
        comment: "Every latched fault of one joint, sent when they change.",
    },
    Layout {
        function: Function::Sync,
        name: "Sync",
        node: NodeField::Zero,
        sender: Sender::Brain,
        min_len: 1,
        len: 1,
        signals: &[Signal::u8("counter", 0, "period counter, wrapping")],
        comment: "Start of a control period, from the brain; the nodes time their joint states by it.",
    },
    Layout {
        function: Function::GroupTorque,
        name: "GroupTorque",
        node: NodeField::Group,
        sender: Sender::Brain,
        min_len: 8,
        len: 8,
        signals: &GROUP_TORQUE,
        comment: "Gait-axis torques of modules 4g+1..4g+4 (the policy's command); -32768 = no command.",
    },
    Layout {
        function: Function::NodeCommand,
        name: "NodeCommand",
        node: NodeField::Destination,
        sender: Sender::Brain,
        min_len: 2,
        len: 2,
        signals: &[
            Signal::u8("command", 0, "what to do")
                .named(&[(1, "Stop"), (2, "ClearFaults"), (3, "SetGaitAxis"), (4, "LoadDefaults")])
                .selector(),
            Signal::u8("stop_axes", 1, AXES).named(AxisMask::NAMES).when(1),
            Signal::u8("clear_axes", 1, AXES).named(AxisMask::NAMES).when(2),
            Signal::u8("gait_axis", 1, "the joint the group torques drive").named(Axis::NAMES).when(3),
            Signal::u8("defaults_axes", 1, AXES).named(AxisMask::NAMES).when(4),
        ],
        comment: "Stop, clear faults, choose the gait axis or load the boot parameters.",
    },
    Layout {
        function: Function::Setpoint,
        name: "Setpoint",
        node: NodeField::Destination,
        sender: Sender::Brain,
        min_len: 8,
        len: 8,
        signals: &[
            Signal::u8("axis", 0, AXIS).named(Axis::NAMES),
            Signal::u8("mode", 1, "requested mode").named(Mode::NAMES),
            Signal::fixed16::<Rad>("position", 2, "target angle (Position mode)"),
            Signal::fixed16::<RadPerSec>("speed", 4, "target speed, or the shaper's limit in Position mode"),
            Signal::fixed16::<NewtonMeter>("torque", 6, "torque command or feed-forward"),
        ],
        comment: "Mode and setpoint of one joint; in mode Off the other fields are zero.",
    },
    Layout {
        function: Function::JointStateYaw,
        name: "JointStateYaw",
        node: NodeField::Module,
        sender: Sender::Node,
        min_len: 8,
        len: 8,
        signals: &JOINT_STATE,
        comment: "State of a module's yaw joint, once per control period.",
    },
    Layout {
        function: Function::JointStatePitch,
        name: "JointStatePitch",
        node: NodeField::Module,
        sender: Sender::Node,
        min_len: 8,
        len: 8,
        signals: &JOINT_STATE,
        comment: "State of a module's pitch joint, once per control period.",
    },
    Layout {
        function: Function::BodyState,
        name: "BodyState",
        node: NodeField::Module,
        sender: Sender::Estimator,
        min_len: 8,
        len: 8,
        signals: &[
            Signal::fixed16::<Meter>("lateral", 0, "p_y, off the commanded line"),
            Signal::fixed16::<MeterPerSec>("vx", 2, "velocity along the commanded direction"),
            Signal::fixed16::<MeterPerSec>("vy", 4, "velocity across it"),
            Signal::u8("contact", 6, "whether the module touches the ground").named(BOOL),
            Signal {
                scale: core::f64::consts::TAU / Roll::PER_TURN as f64,
                ..Signal::new("roll", 56, 8, Kind::Signed, "roll about the module's long axis, 0 upright")
            }
            .unit("rad"),
        ],
        comment: "One module's motion in the commanded frame, from the estimator (motion capture).",
    },
    Layout {
        function: Function::Heartbeat,
        name: "Heartbeat",
        node: NodeField::Source,
        sender: Sender::Node,
        min_len: 8,
        len: 8,
        signals: &[
            Signal::u8("state", 0, "life-cycle state").named(NodeState::NAMES),
            Signal::new("yaw_mode", 8, 4, Kind::Unsigned, "mode of the yaw joint").named(Mode::NAMES),
            Signal::new("pitch_mode", 12, 4, Kind::Unsigned, "mode of the pitch joint").named(Mode::NAMES),
            Signal::new("uptime", 16, 16, Kind::Unsigned, "seconds since boot, wrapping").unit("s"),
            Signal::new("rejected", 32, 16, Kind::Unsigned, "frames refused, saturating"),
            Signal::new("bus_errors", 48, 16, Kind::Unsigned, "transmit failures and overruns, saturating"),
        ],
        comment: "Liveness and error counters of a node.",
    },
    Layout {
        function: Function::ParamRequest,
        name: "ParamRequest",
        node: NodeField::Destination,
        sender: Sender::Brain,
        min_len: 3,
        len: 7,
        signals: &[
            Signal::u8("op", 0, "read (3 bytes) or write (7 bytes)")
                .named(&[(0, "Read"), (1, "Write")])
                .selector(),
            Signal::u8("axis", 1, AXIS).named(Axis::NAMES),
            Signal::u8(PARAM, 2, "the parameter (the joint's table, docs/joint.md)"),
            Signal::new("value", 24, 32, Kind::Float, "the value to write, SI units").when(1),
        ],
        comment: "Parameter read or write; a read is 3 bytes long.",
    },
    Layout {
        function: Function::ParamResponse,
        name: "ParamResponse",
        node: NodeField::Module,
        sender: Sender::Node,
        min_len: 8,
        len: 8,
        signals: &[
            Signal::u8("op", 0, "whether the request was a write").named(&[(0, "Read"), (1, "Write")]),
            Signal::u8("status", 1, "outcome").named(ParamStatus::NAMES),
            Signal::u8("axis", 2, AXIS).named(Axis::NAMES),
            Signal::u8(PARAM, 3, "the parameter (the joint's table, docs/joint.md)"),
            Signal::new("value", 32, 32, Kind::Float, "the value in force after the request, SI units"),
        ],
        comment: "The answer to a parameter request.",
    },
    Layout {
        function: Function::TransferControl,
        name: "TransferControl",
        node: NodeField::Destination,
        sender: Sender::Tool,
        min_len: 2,
        len: 7,
        signals: &[
            Signal::u8("op", 0, "start (7 bytes), end (6) or abort (2)")
                .named(&[(0, "Start"), (1, "End"), (2, "Abort")])
                .selector(),
            Signal::u8("session", 1, "session number chosen by the sender"),
            Signal::u8("kind", 2, "what the transfer carries").named(TransferKind::NAMES).when(0),
            Signal::new("len", 24, 32, Kind::Unsigned, "payload length").unit("B").when(0),
            Signal::new("crc", 16, 32, Kind::Unsigned, "CRC-32 (ISO-HDLC) of the payload").when(1),
        ],
        comment: "Start, end or abort of a segmented transfer. The payload (a policy blob, a postcard \
                  parameter set) spans many frames and ends with a CRC-32: a DBC cannot reassemble or \
                  check it; snake decode does.",
    },
    Layout {
        function: Function::TransferData,
        name: "TransferData",
        node: NodeField::Destination,
        sender: Sender::Tool,
        min_len: 2,
        len: 8,
        signals: &[
            Signal::u8("seq", 0, "segment number from 0, wrapping"),
            Signal::u8("byte_1", 1, "payload byte"),
            Signal::u8("byte_2", 2, "payload byte"),
            Signal::u8("byte_3", 3, "payload byte"),
            Signal::u8("byte_4", 4, "payload byte"),
            Signal::u8("byte_5", 5, "payload byte"),
            Signal::u8("byte_6", 6, "payload byte"),
            Signal::u8("byte_7", 7, "payload byte"),
        ],
        comment: "One segment of a transfer: 1 to 7 payload bytes. Their meaning is the reassembled \
                  payload's, which a DBC cannot express; snake decode reassembles it.",
    },
    Layout {
        function: Function::TransferAck,
        name: "TransferAck",
        node: NodeField::Source,
        sender: Sender::Node,
        min_len: 6,
        len: 6,
        signals: &[
            Signal::u8("session", 0, "the session answered"),
            Signal::u8("status", 1, "outcome").named(AckStatus::NAMES),
            Signal::new("received", 16, 32, Kind::Unsigned, "payload bytes received so far").unit("B"),
        ],
        comment: "The receiver's answer to a transfer's start and end.",
    },
    Layout {
        function: Function::Auth,
        name: "Auth",
        node: NodeField::Module,
        sender: Sender::BrainOrNode,
        min_len: 1,
        len: 8,
        signals: &[
            Signal::u8("op", 0, "the step: request, challenge (module), open, status (module), close")
                .named(&[(0, "Request"), (1, "Challenge"), (2, "Open"), (3, "Status"), (4, "Close")])
                .selector(),
            Signal::new("nonce", 8, 48, Kind::Unsigned, "never issued before by this module").when(1),
            Signal::u8("open_seconds", 1, "session length asked for").unit("s").when(2),
            Signal::new("tag", 16, 48, Kind::Unsigned, "truncated HMAC-SHA256 of the challenge").when(2),
            Signal::u8("status", 1, "outcome").named(AuthStatus::NAMES).when(3),
            Signal::u8("status_seconds", 2, "seconds the session stays open").unit("s").when(3),
        ],
        comment: "A configuration session's handshake (docs/security.md): parameter writes, parameter sets \
                  and LoadDefaults are taken only inside a session the brain opened by challenge-response.",
    },
];
