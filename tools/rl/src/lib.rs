//! Off-policy actor-critic reinforcement learning for the snake trainer: TD3 and SAC (thesis
//! chapter 4) over an [`Env`] the caller implements, with the snake environment in `snake-env` (`tools/env`) and
//! the `snake train` / `snake eval` commands in `tools` built on it.
//!
//! - [`Env`] / [`Step`]: the task. `terminated` is a true terminal (the target does not
//!   bootstrap), `truncated` a time limit (it does).
//! - [`Config`]: every hyperparameter, serde-able; defaults are Stable-Baselines3's (the thesis gives
//!   none) with 64x64 networks and Ornstein-Uhlenbeck exploration for TD3 ([`config`](Config)).
//! - [`Trainer`]: steps several environments in parallel on the machine's cores while it does the
//!   gradient updates the stored transitions have paid for, stores the transitions in environment
//!   order (as n-step returns with `n_step` > 1, [`NStep`]), updates at `gradient_steps` per
//!   `train_freq` transitions, and reports to an [`Observer`] per finished episode
//!   ([`EpisodeEnd`]) and per update batch ([`UpdateReport`]); either callback can return
//!   [`Control::Stop`]. Same seed and environment count give the same run on the same machine,
//!   whatever the thread count.
//! - Checkpoints: [`Trainer::save`] / [`Trainer::load`] (networks, targets, Adam moments,
//!   counters, random streams, the replay buffer, and each environment's reset seed and actions
//!   since, which resuming replays): a resumed run is the uninterrupted run bit for bit. Bad files,
//!   and environments that do not replay to their checkpointed state, come back as
//!   [`CheckpointError`].
//! - [`Policy`]: the deterministic actor (`tanh(mean)` for SAC) in plain f32, with
//!   [`Policy::act`] and the safetensors export the quantizer reads ([`Policy::to_safetensors`]).
//! - [`Pendulum`]: gymnasium's Pendulum-v1, the validation task (tests/pendulum.rs).
//!
//! Gradients come from burn 0.22 (its pure-Rust `flex` CPU backend, one thread: small networks
//! lose to threading overhead); the weights and Adam state live on the host, see [`Mlp`].
//!
//! ```no_run
//! use snake_rl::{Config, Control, EpisodeEnd, Observer, Pendulum, PendulumEpisode, Trainer};
//!
//! struct Progress;
//! impl Observer<PendulumEpisode> for Progress {
//!     fn episode(&mut self, end: EpisodeEnd<PendulumEpisode>) -> Control {
//!         println!("episode {} (env {}): return {:.1}", end.episode, end.env, end.episode_return);
//!         Control::Continue
//!     }
//! }
//!
//! let config = Config { seed: 1, ..Config::default() }; // TD3, 64x64
//! let mut trainer = Trainer::new(config, vec![Pendulum::default(); 2])?;
//! trainer.run(20_000, &mut Progress);
//! trainer.save("run.ckpt".as_ref())?;
//! std::fs::write("actor.safetensors", trainer.policy().to_safetensors()?)?;
//! let resumed = Trainer::load("run.ckpt".as_ref(), vec![Pendulum::default(); 2])?;
//! let action = resumed.policy().act(&[1.0, 0.0, 0.0]);
//! # let _ = action;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod actor;
mod adam;
mod agent;
mod canonical;
mod checkpoint;
mod config;
mod critic;
mod env;
mod mlp;
mod noise;
mod nstep;
mod pendulum;
mod policy;
mod replay;
mod rng;
mod sac;
mod td3;
mod trainer;

pub use actor::{ActorShape, Window};
pub use adam::Adam;
pub use agent::Agent;
pub use checkpoint::CheckpointError;
pub use config::{Algorithm, Config, SacConfig, Td3Config};
pub use critic::TwinCritic;
pub use env::{Env, Step};
pub use mlp::{LAYERS, Layer, Mlp};
pub use noise::{Noise, NoiseConfig};
pub use nstep::{NStep, Ready};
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
