//! The commands the brain's parts build: the supervisor (`brain.rs`), the policy gait and the
//! planner send the same few shapes of frame.

use snake_protocol::units::{Angle, Fixed16, Speed, Torque};
use snake_protocol::{Axis, Command, Destination, Message, Mode, ModuleId, NodeCommand, Setpoint};

/// A Position-mode setpoint with a shaper speed limit (0: the joint's own); the target is within
/// ±3.27 rad by the gait's and the joints' limits, and a larger one saturates (the joint then
/// refuses it as out of range, and counts it).
pub(crate) fn position(module: ModuleId, axis: Axis, target: f32, speed: f32) -> Message {
    Message::Setpoint(Setpoint {
        dest: Destination::Module(module),
        axis,
        mode: Mode::Position,
        position: Fixed16::saturating_from_si(target).value,
        speed: Fixed16::saturating_from_si(speed).value,
        torque: Fixed16::ZERO,
    })
}

/// A Torque-mode setpoint: what switches a joint into Torque mode (the group frames then carry its
/// torques).
pub(crate) fn torque(module: ModuleId, axis: Axis, torque: Torque) -> Message {
    Message::Setpoint(Setpoint {
        dest: Destination::Module(module),
        axis,
        mode: Mode::Torque,
        position: Angle::ZERO,
        speed: Speed::ZERO,
        torque,
    })
}

/// A node command to every joint module.
pub(crate) fn to_all(command: Command) -> Message {
    Message::NodeCommand(NodeCommand { dest: Destination::All, command })
}

/// A node command to one joint module.
pub(crate) fn to_module(module: ModuleId, command: Command) -> Message {
    Message::NodeCommand(NodeCommand { dest: Destination::Module(module), command })
}
