//! Hyperparameters, serde-able so a run's log and checkpoint carry them.
//!
//! The thesis (chapter 4) gives the algorithms but no hyperparameter table; it says only that
//! Ornstein-Uhlenbeck noise explored in every run and that learning rates were "relatively higher
//! than common values". So every default here is Stable-Baselines3's (2.x) for the same algorithm,
//! except: the hidden layers are 64x64 (the size the MCU runs and that trains fastest here, see
//! docs/training.md), TD3 explores with Ornstein-Uhlenbeck noise as the thesis does (SB3 has no
//! default noise), and Adam's epsilon is PyTorch's 1e-8 (burn's default is 1e-5).

use serde::{Deserialize, Serialize};

use crate::actor::ActorShape;
use crate::noise::NoiseConfig;

/// Everything a training run is configured by.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub algorithm: Algorithm,
    /// Hidden widths H1, H2 of every network.
    pub hidden: [usize; 2],
    pub seed: u64,
    /// Discount factor γ (SB3: 0.99).
    pub gamma: f32,
    /// Polyak rate τ of the target networks (SB3: 0.005).
    pub tau: f32,
    /// Minibatch size (SB3: 256).
    pub batch_size: usize,
    /// Replay capacity in transitions (SB3: 1,000,000).
    pub buffer_size: usize,
    /// Transitions taken with uniformly random actions before the policy acts, and before any
    /// update (SB3's `learning_starts`: 100).
    pub learning_starts: u64,
    /// Transitions (summed over all environments) between update batches (SB3's `train_freq`: 1).
    pub train_freq: u64,
    /// Gradient updates per batch (SB3's `gradient_steps`: 1).
    pub gradient_steps: u64,
    /// Steps of reward summed before the target bootstraps (SB3's `n_steps`: 1).
    pub n_step: usize,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::default(),
            hidden: [64, 64],
            seed: 0,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            buffer_size: 1_000_000,
            learning_starts: 100,
            train_freq: 1,
            gradient_steps: 1,
            n_step: 1,
        }
    }
}

/// The algorithm and its own hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    Td3(Td3Config),
    Sac(SacConfig),
}

impl Default for Algorithm {
    fn default() -> Self {
        Self::Td3(Td3Config::default())
    }
}

impl Algorithm {
    pub fn name(&self) -> &'static str {
        match self {
            Self::Td3(_) => "td3",
            Self::Sac(_) => "sac",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Td3Config {
    /// Adam's learning rate for actor and critics (SB3: 1e-3).
    pub learning_rate: f32,
    /// Critic updates per actor and target update (SB3: 2).
    pub policy_delay: u64,
    /// σ of the target policy smoothing noise (SB3: 0.2).
    pub target_noise: f32,
    /// The smoothing noise is clipped to ±c (SB3: 0.5).
    pub target_noise_clip: f32,
    /// Exploration noise on the actions taken (thesis: Ornstein-Uhlenbeck; SB3's OU defaults θ 0.15,
    /// dt 0.01; σ 0.1, the TD3 paper's exploration σ).
    pub exploration: NoiseConfig,
    /// The actor network: dense over the whole observation (the thesis's), or shared by every
    /// joint over a modular observation.
    pub actor: ActorShape,
}

impl Default for Td3Config {
    fn default() -> Self {
        Self {
            learning_rate: 1e-3,
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            exploration: NoiseConfig::OrnsteinUhlenbeck { sigma: 0.1, theta: 0.15, dt: 0.01 },
            actor: ActorShape::Dense,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    /// Adam's learning rate for actor, critics and temperature (SB3: 3e-4).
    pub learning_rate: f32,
    /// The temperature α at the start (SB3's `ent_coef = "auto"` starts at 1.0).
    pub initial_alpha: f32,
    /// Tune α towards the target entropy (SB3: yes); otherwise α stays at `initial_alpha`.
    pub learn_alpha: bool,
    /// Target entropy H̄; `None` is SB3's `-action_len`.
    pub target_entropy: Option<f32>,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self { learning_rate: 3e-4, initial_alpha: 1.0, learn_alpha: true, target_entropy: None }
    }
}
