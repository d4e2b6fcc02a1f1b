//! The CAN protocol of the modular snake robot: the one definition of everything on its buses.
//!
//! Two logical buses share this crate. The **robot bus** (classic CAN 2.0A, 1 Mbit/s, 11-bit ids)
//! carries what a real robot would: commands, states, heartbeats, faults, parameters and transfers.
//! The **plant link** (CAN FD) is the simulator's stand-in for the wires inside a module.
//!
//! # Identifiers
//!
//! `id = function << 6 | node`; the lowest id wins arbitration, so function codes are priorities
//! ([`Function`]). The node field is the source or the destination as the table says; 0 is the brain,
//! or every node for a destination.
//!
//! # Frame layouts
//!
//! All multi-byte fields are little-endian. Scaled integers ([`units`]) have these resolutions:
//!
//! | field        | type | resolution   | range                  |
//! |--------------|------|--------------|------------------------|
//! | angle        | i16  | 1e-4 rad     | ±3.2767 rad            |
//! | joint speed  | i16  | 1e-3 rad/s   | ±32.767 rad/s          |
//! | torque       | i16  | 1e-3 N m     | ±32.767 N m            |
//! | position     | i16  | 1e-3 m       | ±32.767 m              |
//! | velocity     | i16  | 1e-3 m/s     | ±32.767 m/s            |
//! | plant angle  | i32  | 1e-6 rad     | ±2147 rad              |
//! | plant speed  | i32  | 1e-6 rad/s   | ±2147 rad/s            |
//! | plant current| i32  | 1e-6 A       | ±2147 A                |
//! | plant torque | i32  | 1e-6 N m     | ±2147 N m              |
//!
//! | code | function          | node field  | bytes | layout                                              |
//! |------|-------------------|-------------|-------|-----------------------------------------------------|
//! | 0    | EStop             | source      | 1     | cause                                               |
//! | 1    | Fault             | source      | 3     | axis, faults: u16                                   |
//! | 2    | Sync              | 0           | 1     | counter                                             |
//! | 3    | GroupTorque       | group 0..=15| 8     | 4 × torque (i16::MIN = no command)                  |
//! | 4    | NodeCommand       | destination | 2     | command (1 stop, 2 clear faults, 3 gait axis, 4 load defaults), arg |
//! | 5    | Setpoint          | destination | 8     | axis, mode, angle, speed, torque                    |
//! | 6, 7 | JointState yaw, pitch | source  | 8     | angle, speed, torque, flags: u16 (faults 0..=11, limits 12..=14) |
//! | 8    | BodyState         | module      | 8     | lateral position, v_x, v_y, contact (0/1), roll: i8 (256 per turn) |
//! | 9    | Heartbeat         | source      | 8     | state, modes (yaw low nibble), uptime s: u16, rejected: u16, bus errors: u16 |
//! | 10   | ParamRequest      | destination | 3 / 7 | op (0 read, 1 write), axis, param, [value: f32]     |
//! | 11   | ParamResponse     | source      | 8     | op, status, axis, param, value: f32                 |
//! | 12   | TransferControl   | destination | 7/6/2 | see [`transfer`]                                    |
//! | 13   | TransferData      | destination | 2..=8 | seq, 1..=7 payload bytes                            |
//! | 14   | TransferAck       | source      | 6     | session, status, received: u32                      |
//! | 15   | Auth              | module      | 1..=8 | op, then per op: see [`auth`]                       |
//! | 30   | PlantSensor (FD)  | module      | 32    | see [`plant`]                                       |
//! | 31   | PlantActuator (FD)| module      | 12    | see [`plant`]                                       |
//!
//! Decoding is total and canonical: every (id, bytes) pair gives a [`Message`] or a [`DecodeError`],
//! never a panic, and an accepted frame re-encodes to the same bytes. [`busload`] turns a schedule into
//! bits per second with worst-case bit stuffing.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

pub mod auth;
pub mod busload;
#[cfg(any(test, feature = "std"))]
pub mod dbc;
mod enums;
mod error;
pub mod fault;
mod frame;
pub mod gait;
mod id;
pub mod layout;
pub mod limits;
mod message;
pub mod plant;
mod queue;
mod signals;
pub mod transfer;
pub mod units;
mod wire;

#[cfg(test)]
mod tests;

pub use enums::{Axis, AxisMask, Mode, NodeState, StopCause};
pub use error::DecodeError;
pub use fault::{Fault, FaultSet, Limit, LimitSet};
pub use frame::{ClassicFrame, FD_LENGTHS, FdFrame, Frame};
pub use id::{CanId, Destination, Function, ID_MAX, ModuleId, NODE_MAX, Source};
pub use message::{
    BodyState, Command, EStop, FaultReport, GROUP_SIZE, GroupIndex, GroupTorque, Heartbeat, JointState,
    Message, NodeCommand, ParamId, ParamOp, ParamRequest, ParamResponse, ParamStatus, Setpoint, Sync,
};
pub use queue::TxQueue;
pub use signals::{SignalValue, Signals};
