//! The 11-bit identifier map.
//!
//! An identifier is `function << 6 | node`. CAN arbitration lets the lowest identifier win, so the
//! function code is the priority: a fault outranks a command, a command outranks a state report, and
//! bulk transfers only use what is left over. Within one function the lower node wins.

use crate::DecodeError;

/// Bits of the identifier that carry the node field.
pub const NODE_BITS: u16 = 6;
/// Largest value of the node field.
pub const NODE_MAX: u8 = (1 << NODE_BITS) - 1;
/// Largest standard (11-bit) identifier.
pub const ID_MAX: u16 = 0x7FF;

/// The function code: the upper five bits of an identifier, in priority order (lowest wins).
///
/// The numbers are part of the protocol and never change meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum Function {
    /// Emergency stop; node field = source.
    EStop = 0,
    /// Latched fault report of one joint; node field = source module.
    Fault = 1,
    /// Start of a control period, from the brain; node field = 0.
    Sync = 2,
    /// Gait-axis torques of four consecutive modules; node field = group index.
    GroupTorque = 3,
    /// Stop, clear faults, choose the gait axis; node field = destination (0 = all).
    NodeCommand = 4,
    /// Mode and setpoint of one joint; node field = destination (0 = all).
    Setpoint = 5,
    /// State of a module's yaw joint; node field = source module.
    JointStateYaw = 6,
    /// State of a module's pitch joint; node field = source module.
    JointStatePitch = 7,
    /// Lateral position and velocities of one module in the commanded frame; node field = module.
    BodyState = 8,
    /// Liveness and error counters; node field = source (0 = brain).
    Heartbeat = 9,
    /// Parameter read or write; node field = destination (0 = all).
    ParamRequest = 10,
    /// Answer to a parameter request; node field = source.
    ParamResponse = 11,
    /// Start, end or abort of a segmented transfer; node field = destination (0 = brain and all).
    TransferControl = 12,
    /// One segment of a transfer; node field = destination.
    TransferData = 13,
    /// Receiver's answer to a transfer; node field = source.
    TransferAck = 14,
    /// A configuration session's handshake (`auth`); node field = the module, either direction.
    Auth = 15,
    /// Plant link: sensor frame from the simulator to a module; node field = module.
    PlantSensor = 30,
    /// Plant link: actuator frame from a module to the simulator; node field = module.
    PlantActuator = 31,
}

impl Function {
    /// The function whose code is `code`.
    pub fn from_code(code: u8) -> Result<Self, DecodeError> {
        use Function::*;
        Ok(match code {
            0 => EStop,
            1 => Fault,
            2 => Sync,
            3 => GroupTorque,
            4 => NodeCommand,
            5 => Setpoint,
            6 => JointStateYaw,
            7 => JointStatePitch,
            8 => BodyState,
            9 => Heartbeat,
            10 => ParamRequest,
            11 => ParamResponse,
            12 => TransferControl,
            13 => TransferData,
            14 => TransferAck,
            15 => Auth,
            30 => PlantSensor,
            31 => PlantActuator,
            other => return Err(DecodeError::UnknownFunction(other)),
        })
    }
}

/// A standard 11-bit CAN identifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CanId(u16);

impl CanId {
    /// The identifier of `function` with node field `node`; `None` if `node` exceeds [`NODE_MAX`].
    pub const fn new(function: Function, node: u8) -> Option<Self> {
        if node > NODE_MAX {
            return None;
        }
        Some(Self(((function as u16) << NODE_BITS) | node as u16))
    }

    /// The identifier of `function` with the low six bits of `node`, for encoders whose node fields
    /// are in range by construction.
    pub(crate) const fn masked(function: Function, node: u8) -> Self {
        Self(((function as u16) << NODE_BITS) | (node & NODE_MAX) as u16)
    }

    /// Checks that `raw` fits in 11 bits.
    pub const fn from_raw(raw: u16) -> Result<Self, DecodeError> {
        if raw > ID_MAX {
            return Err(DecodeError::IdOutOfRange(raw));
        }
        Ok(Self(raw))
    }

    /// The 11-bit value.
    pub const fn raw(self) -> u16 {
        self.0
    }

    /// The function code (upper five bits), not yet checked against [`Function`].
    pub const fn function_code(self) -> u8 {
        (self.0 >> NODE_BITS) as u8
    }

    /// The node field (lower six bits).
    pub const fn node(self) -> u8 {
        (self.0 & NODE_MAX as u16) as u8
    }
}

/// A module's node id, 1..=63. Module 1 is the head.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ModuleId(u8);

impl ModuleId {
    /// Module 1, the head.
    pub const HEAD: Self = Self(1);

    /// The module `id`; `None` unless 1..=63.
    pub const fn new(id: u8) -> Option<Self> {
        if id == 0 || id > NODE_MAX { None } else { Some(Self(id)) }
    }

    /// The node field value.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// Its index in a list of modules, module 1 first (the head's is 0).
    pub const fn index(self) -> usize {
        self.0 as usize - 1
    }

    /// The module at `index` of a list of modules, module 1 first; `None` past module 63.
    pub const fn at_index(index: usize) -> Option<Self> {
        if index < NODE_MAX as usize { Some(Self(index as u8 + 1)) } else { None }
    }

    pub(crate) fn from_node_field(node: u8) -> Result<Self, DecodeError> {
        Self::new(node).ok_or(DecodeError::BadNode(node))
    }
}

/// Who a frame is for: every node, or one module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Destination {
    /// Node field 0: the brain and every module.
    All,
    /// One module.
    Module(ModuleId),
}

impl Destination {
    /// Whether a node with id `me` must handle a frame sent here.
    pub fn includes(self, me: ModuleId) -> bool {
        match self {
            Destination::All => true,
            Destination::Module(m) => m == me,
        }
    }

    pub(crate) fn node_field(self) -> u8 {
        match self {
            Destination::All => 0,
            Destination::Module(m) => m.get(),
        }
    }

    pub(crate) fn from_node_field(node: u8) -> Self {
        ModuleId::new(node).map_or(Destination::All, Destination::Module)
    }
}

/// Who sent a frame: the brain (node field 0) or a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// Node field 0.
    Brain,
    /// A module.
    Module(ModuleId),
}

impl Source {
    pub(crate) fn node_field(self) -> u8 {
        match self {
            Source::Brain => 0,
            Source::Module(m) => m.get(),
        }
    }

    pub(crate) fn from_node_field(node: u8) -> Self {
        ModuleId::new(node).map_or(Source::Brain, Source::Module)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_round_trips_and_priorities_are_ordered() {
        let mut last = None;
        for code in 0..32u8 {
            if let Ok(f) = Function::from_code(code) {
                assert_eq!(f as u8, code);
                assert!(last < Some(f));
                last = Some(f);
            }
        }
        assert!(Function::EStop < Function::Sync);
        assert!(Function::GroupTorque < Function::JointStateYaw);
        assert!(Function::Heartbeat < Function::TransferData);
    }

    #[test]
    fn id_packs_function_and_node() {
        let id = CanId::new(Function::Setpoint, 7).unwrap();
        assert_eq!(id.raw(), (5 << 6) | 7);
        assert_eq!(id.function_code(), 5);
        assert_eq!(id.node(), 7);
        assert!(CanId::new(Function::Setpoint, 64).is_none());
        assert!(CanId::from_raw(0x800).is_err());
        assert_eq!(CanId::new(Function::PlantActuator, 63).unwrap().raw(), ID_MAX);
    }
}
