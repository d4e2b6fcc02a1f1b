//! Off-policy actor-critic reinforcement learning for the snake trainer.

mod adam;
mod agent;
mod checkpoint;
mod config;
mod critic;
mod env;
mod mlp;
mod noise;
mod pendulum;
mod policy;
mod replay;
mod rng;
mod sac;
mod td3;
mod trainer;

pub use adam::Adam;
pub use agent::Agent;
pub use checkpoint::CheckpointError;
pub use config::{Algorithm, Config, SacConfig, Td3Config};
pub use critic::TwinCritic;
pub use env::{Env, Step};
pub use mlp::{LAYERS, Layer, Mlp};
pub use noise::{Noise, NoiseConfig};
pub use pendulum::{Pendulum, PendulumEpisode};
pub use policy::{Policy, PolicyError};
pub use replay::{Batch, ReplayBuffer};
pub use rng::Rng;
pub use sac::Sac;
pub use td3::Td3;
pub use trainer::{Control, EpisodeEnd, Observer, Outcome, SetupError, Slot, Trainer, UpdateReport};

/// Observation and action lengths of a task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Sizes {
    pub observation: usize,
    pub action: usize,
}

/// What one gradient update reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Losses {
    /// The critics' TD loss.
    pub critic: f32,
    /// The actor's loss, on updates that changed the actor.
    pub actor: Option<f32>,
    /// SAC's temperature α after the update.
    pub alpha: Option<f32>,
    /// SAC's temperature loss.
    pub alpha_loss: Option<f32>,
}
