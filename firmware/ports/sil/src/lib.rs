//! Software in the loop: the joint and brain firmware (`snake-joint`, `snake-brain`) on CAN buses,
//! in lockstep with the simulated robot (`snake-sim`).
//!
//! Two logical buses behind one [`CanBus`] trait: the robot bus (what a real robot carries) and
//! the plant link (the simulator standing in for each module's encoders and motor driver). Each has
//! an in-process implementation ([`hub::Hub`], deterministic, on virtual time, with arbitration and
//! bit timing) and a SocketCAN one. The runners only move frames; all node logic is the firmware's.

pub mod bus;
pub mod faulty;
pub mod frame;
pub mod hub;
pub mod lockstep;
pub mod posture;
pub mod processes;
pub mod record;
pub mod replay;
pub mod runner;
#[cfg(target_os = "linux")]
pub mod socketcan_bus;
#[cfg(target_os = "linux")]
pub mod sockets;

pub use bus::{BusError, CanBus};
pub use frame::BusFrame;
pub use lockstep::{Babbler, Crash, KnockOver, Sil, SilConfig, SilError, SilReport, SilStats};
