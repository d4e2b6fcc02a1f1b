//! The reinforcement-learning environment of thesis sections 4.5-4.7 on the simulator, in process
//! and without buses, for training speed: observation (the layout of `snake-policy`), N-1 yaw
//! torques as the action, the reward of eq. 4.24 term by term, the termination conditions, the
//! initial-state randomisation of section 5.1 and straight or curved commanded paths.

mod course;
mod crawl;
mod faults;
mod reward;

pub use course::Course;
pub use crawl::{End, EnvConfig, EnvError, EnvStep, Episode, SnakeEnv};
pub use faults::RandomFaults;
pub use reward::{CrossingCounter, StepInputs, Terms, Weights};
