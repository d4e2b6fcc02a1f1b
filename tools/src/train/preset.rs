//! How a run trains: the thesis's settings (Stable-Baselines3's defaults, one gradient update per
//! transition, two environments on the 1 ms physics), or the faster ones `snake train` uses by
//! default. `snake bench train` measures one against the other.

use snake_rl::{Algorithm, Config, SacConfig, Td3Config};

use super::Task;

/// What a training run learns: the task and the algorithm (`snake train`, `snake bench train`).
#[derive(Debug, Clone, clap::Args)]
pub struct Learning {
    #[command(flatten)]
    pub task: Task,
    /// The algorithm.
    #[arg(long, value_enum, default_value_t = AlgorithmName::Td3)]
    pub algorithm: AlgorithmName,
}

/// The thesis's two algorithms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AlgorithmName {
    /// Twin delayed DDPG (Fujimoto et al. 2018).
    Td3,
    /// Soft actor-critic (Haarnoja et al. 2018).
    Sac,
}

impl AlgorithmName {
    /// Its name as the plots and logs print it.
    pub fn label(self) -> &'static str {
        match self {
            Self::Td3 => "TD3",
            Self::Sac => "SAC",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// As the thesis trains (SB3's defaults): 2 environments, 1 ms physics, batch 256, one
    /// update per transition, one-step returns.
    Thesis,
    /// 16 environments on the 2 ms physics, one update of batch 256 per 4 transitions, 3-step
    /// returns: the updates and the physics share the cores (docs/training.md).
    Fast,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Self::Thesis => "thesis",
            Self::Fast => "fast",
        }
    }

    /// Environments stepped in parallel.
    pub fn envs(self) -> usize {
        match self {
            Self::Thesis => 2,
            Self::Fast => 16,
        }
    }

    /// The physics step, ms. 2 ms keeps the shipped policy's speed within 0.5 % and its energy
    /// within 1 % of the 1 ms plant it is evaluated and run on (docs/training.md).
    pub fn physics_ms(self) -> f32 {
        match self {
            Self::Thesis => 1.0,
            Self::Fast => 2.0,
        }
    }

    /// `task` on this preset's physics step, unless the task gives its own.
    pub fn task(self, task: &Task) -> Task {
        Task { physics_ms: Some(task.physics_ms.unwrap_or(self.physics_ms())), ..task.clone() }
    }

    /// The learner's hyperparameters for `algorithm`.
    pub fn config(self, algorithm: AlgorithmName) -> Config {
        let algorithm = match algorithm {
            AlgorithmName::Sac => Algorithm::Sac(SacConfig::default()),
            AlgorithmName::Td3 => Algorithm::Td3(Td3Config::default()),
        };
        let base = Config { algorithm, ..Config::default() };
        match self {
            Self::Thesis => base,
            Self::Fast => Config { train_freq: 4, n_step: 3, learning_starts: 2_000, ..base },
        }
    }
}
