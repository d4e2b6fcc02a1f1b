//! One of the two algorithms, behind the calls the trainer makes.

use crate::config::{Algorithm, Config};
use crate::noise::Noise;
use crate::policy::Policy;
use crate::replay::Batch;
use crate::rng::Rng;
use crate::sac::Sac;
use crate::td3::Td3;
use crate::{Losses, Sizes};

#[derive(Clone, Debug, PartialEq)]
pub enum Agent {
    Td3(Td3),
    Sac(Sac),
}

impl Agent {
    /// Fresh networks for `config`, initialised from `rng`.
    pub fn new(config: &Config, sizes: Sizes, rng: &mut Rng) -> Self {
        match &config.algorithm {
            Algorithm::Td3(c) => Self::Td3(Td3::new(sizes, c.clone(), config.hidden, rng)),
            Algorithm::Sac(c) => Self::Sac(Sac::new(sizes, c.clone(), config.hidden, rng)),
        }
    }

    pub fn sizes(&self) -> Sizes {
        match self {
            Self::Td3(a) => a.sizes,
            Self::Sac(a) => a.sizes,
        }
    }

    /// The deterministic action, as the exported policy computes it.
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        match self {
            Self::Td3(a) => a.act(observation),
            Self::Sac(a) => a.act(observation),
        }
    }

    /// The action to explore with: TD3's deterministic action plus `noise`, clipped to [-1, 1];
    /// a sample of SAC's stochastic policy (which ignores `noise`).
    pub fn explore(&self, observation: &[f32], noise: &mut Noise, rng: &mut Rng) -> Vec<f32> {
        match self {
            Self::Td3(a) => {
                let action = a.act(observation);
                action.iter().zip(noise.sample(rng)).map(|(a, n)| (a + n).clamp(-1.0, 1.0)).collect()
            }
            Self::Sac(a) => a.sample(observation, rng),
        }
    }

    pub fn update(&mut self, batch: &Batch, config: &Config, rng: &mut Rng) -> Losses {
        match self {
            Self::Td3(a) => a.update(batch, config, rng),
            Self::Sac(a) => a.update(batch, config, rng),
        }
    }

    /// Gradient updates done so far.
    pub fn updates(&self) -> u64 {
        match self {
            Self::Td3(a) => a.updates,
            Self::Sac(a) => a.updates,
        }
    }

    /// The deterministic actor, for export and evaluation.
    pub fn policy(&self) -> Policy {
        match self {
            Self::Td3(a) => Policy::with_shape(a.actor.clone(), a.config.actor),
            Self::Sac(a) => Policy::mean_head(&a.actor, a.sizes.action),
        }
    }
}
