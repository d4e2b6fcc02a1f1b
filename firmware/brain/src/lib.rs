//! The brain node: the robot's supervisor and gait source, sans-IO like the joint nodes.
//!
//! Each control period the brain sends a Sync, then the gait's commands. Until a trained policy
//! drives the yaw joints with torques, the gait is the serpenoid `θ_j(t) = A sin(2π f t - j β) + γ`
//! sent as position setpoints, which the joints shape and follow; the pitch joints hold a posture
//! (straight), kept alive by the Sync. The brain watches joint states, heartbeats and fault frames
//! and counts what goes wrong.
#![cfg_attr(not(test), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

mod brain;
mod serpenoid;

pub use brain::{Brain, BrainConfig, JointView, MAX_JOINTS, Observed};
pub use serpenoid::Serpenoid;
