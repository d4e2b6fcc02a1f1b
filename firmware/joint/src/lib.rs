//! Joint firmware of one snake-robot module: the code that runs on each module's MCU for its yaw and
//! pitch joints, sans-IO so the same code runs in the host tests, in SIL processes, under QEMU and on
//! the MCU.
//!
//! # Control chain
//!
//! `setpoint -> command shaper -> position PID -> speed PID -> notch -> torque limiter -> motor`
//! ([`Joint`]). P and I gains are scheduled by eq. 5.1 of the thesis ([`GainSchedule`]); D is small
//! and fixed, on the measurement.
//!
//! # Modes
//!
//! | mode     | commanded by                    | what the joint does                                  | left by |
//! |----------|---------------------------------|------------------------------------------------------|---------|
//! | Off      | boot, Stop, any fault           | no torque                                            | a setpoint (faults cleared) |
//! | Torque   | Setpoint Torque, then GroupTorque | applies the command through notch and limiter      | setpoint, Stop, fault |
//! | Speed    | Setpoint Speed                  | ramps the speed reference at `accel_limit`; speed PID | setpoint, Stop, fault |
//! | Position | Setpoint Position               | shaped profile; position PID feeding the speed PID    | setpoint, Stop, fault |
//!
//! Entering a mode is bumpless: the shaper starts at the measured state, the speed loop's integral
//! at the torque being applied.
//!
//! # Limits and faults
//!
//! Thesis table 3.1 limits: 6.5 N m, 65 deg/s, ±42.5 deg ([`Limits`]). Faults (numbered in
//! `snake_protocol::Fault`, described in `docs/faults.md`) latch, turn the joint off and stay until a
//! ClearFaults command. The command watchdog (`watchdog_s`) needs a fresh torque command per period
//! in Torque mode; in Position and Speed mode the brain's sync keeps a held setpoint alive.
#![cfg_attr(not(test), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

pub mod config;
mod detect;
pub mod filter;
#[cfg(any(test, feature = "golden"))]
pub mod golden;
mod joint;
mod limiter;
mod math;
mod node;
mod pid;
mod schedule;
mod session;
pub mod shaper;

#[cfg(test)]
mod tests;

pub use config::{JointConfig, PARAMS, ParamError, ParamInfo, param};
pub use joint::{Command, CommandError, Joint, Output, Sensor};
pub use limiter::{Limited, Limits};
pub use node::{Counters, Node, NodeConfig, PARAM_SET_BYTES, STATE_LEAD_TICKS, TX_QUEUE};
pub use pid::{Gains, Pid, PidOutput};
pub use schedule::{GainSchedule, weight};
pub use session::Session;
pub use shaper::{Reference, Shaper, ShaperLimits};
