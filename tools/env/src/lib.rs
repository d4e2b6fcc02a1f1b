//! The reinforcement-learning environment of thesis sections 4.5-4.7 on the simulator (host-sim), in
//! process and without buses, for training speed: observation (the layout of `snake-policy`), N-1
//! yaw torques as the action, the reward of eq. 4.24 term by term, the termination conditions, the
//! initial-state randomisation of section 5.1 and straight or curved commanded paths.
//!
//! It sits above the plant: host-sim knows nothing of the firmware, and this crate brings the two
//! together, as the SIL does for the firmware in the loop. With the `rl` feature, [`SnakeEnv`] is a
//! `snake_rl::Env` for the trainer, and [`ModularEnv`] the same robot through the modular
//! observation, for a shared actor trained on several lengths at once.

mod course;
mod crawl;
mod faults;
#[cfg(feature = "rl")]
mod modular;
mod reward;
#[cfg(feature = "rl")]
mod rl;
mod surfaces;
mod task;
mod vector;

pub use course::Course;
pub use crawl::{End, EnvConfig, EnvError, EnvStep, Episode, SnakeEnv};
pub use faults::{RandomFaults, lost_node};
#[cfg(feature = "rl")]
pub use modular::ModularEnv;
pub use reward::{CrossingCounter, StepInputs, Terms, Weights};
pub use surfaces::RandomSurface;
pub use task::{MODULES, Task, surfaces, thesis_faults};
pub use vector::{Buffers, StepInfo, StepOut, VecEnv, next_seed};
