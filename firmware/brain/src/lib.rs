//! The brain node: the robot's supervisor and gait source, sans-IO like the joint nodes.
//!
//! Each control period the brain sends a Sync, then the gait's commands. The yaw joints follow one
//! of two gait sources:
//! - the serpenoid `θ_j(t) = A sin(2π f t - j β) + γ`, sent as position setpoints that the joints
//!   shape and follow: the default, and the safe source the brain falls back to. With
//!   [`Steering`] its offset `γ` also turns the body back onto the commanded line (`steering.rs`);
//! - a trained policy (`snake_policy`, integer inference), whose torques go out as Torque commands
//!   (group torque frames), when the caller passes one to [`Brain::on_period_with`] and every input
//!   it reads is fresh (see `policy_gait.rs`).
//!
//! The pitch joints hold a posture, kept alive by the Sync: straight, or one the planner
//! (`planner.rs`) runs joint by joint on the shaper's settle prediction ([`Brain::start_posture`]).
//! On a robot rolled onto its side the two axes swap these roles (`roles.rs`). The brain watches
//! joint states, body states, heartbeats and fault frames and counts what goes wrong. It can find
//! its chain on the bus, and drives a module whose node is lost as a passive link (`chain.rs`).
#![cfg_attr(not(test), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

mod body;
mod brain;
mod chain;
mod loader;
mod messages;
mod planner;
mod policy_gait;
mod posture;
mod roles;
mod sessions;
mod steering;
mod view;

#[cfg(test)]
mod tests;

/// Most joint modules a brain drives (a 63-module robot).
pub const MAX_JOINTS: usize = 62;

pub use body::{BodyGeometry, Stability};
pub use brain::{Brain, BrainConfig, FALL_SETTLE_S, Observed, RAMP_S, STALL_SETTLE_S, START_RAMP_S};
pub use chain::{ChainReport, DISCOVERY_S};
pub use planner::{Abort, LAG_GRACE_S, MoveLog, Planner, SETTLE_BAND, Status};
pub use policy_gait::{Fallback, POLICY_BLOB_BYTES};
pub use posture::{MAX_MOVES, MAX_PARAMS, Move, Posture, PostureError};
pub use roles::{CAPTURE, Lie};
pub use sessions::SessionCounts;
pub use snake_protocol::gait::Serpenoid;
pub use steering::{Path, PathError, Steerer, Steering};
pub use view::{BodyView, Heard, JointView, MAX_AGE};
