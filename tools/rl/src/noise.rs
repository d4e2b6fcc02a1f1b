//! Exploration noise added to TD3's deterministic actions.

use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// Which noise, and its parameters (in action units: actions span [-1, 1]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum NoiseConfig {
    /// `x += theta (mu - x) dt + sigma sqrt(dt) N(0, 1)` with mu = 0, Stable-Baselines3's
    /// `OrnsteinUhlenbeckActionNoise`; temporally correlated, so a joint keeps pushing one way for
    /// a while, which explores a gait better than white noise. Its stationary deviation is about
    /// `sigma / sqrt(2 theta)`.
    OrnsteinUhlenbeck { sigma: f32, theta: f32, dt: f32 },
    /// Independent `N(0, sigma)` each step (TD3 paper's choice).
    Gaussian { sigma: f32 },
}

/// The noise process of one environment.
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    pub config: NoiseConfig,
    /// The Ornstein-Uhlenbeck state (unused by Gaussian noise).
    pub state: Vec<f32>,
}

impl Noise {
    pub fn new(config: NoiseConfig, action_len: usize) -> Self {
        Self { config, state: vec![0.0; action_len] }
    }

    /// Episodes start from a fresh process.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|x| *x = 0.0);
    }

    /// The next noise vector.
    pub fn sample(&mut self, rng: &mut Rng) -> Vec<f32> {
        match self.config {
            NoiseConfig::OrnsteinUhlenbeck { sigma, theta, dt } => {
                for x in &mut self.state {
                    *x += -theta * *x * dt + sigma * dt.sqrt() * rng.normal();
                }
                self.state.clone()
            }
            NoiseConfig::Gaussian { sigma } => self.state.iter().map(|_| sigma * rng.normal()).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ou_is_correlated_with_the_stationary_spread() {
        let (sigma, theta, dt) = (0.3, 0.15, 0.01);
        let mut noise = Noise::new(NoiseConfig::OrnsteinUhlenbeck { sigma, theta, dt }, 1);
        let mut rng = Rng::new(2);
        let xs: Vec<f32> = (0..400_000).map(|_| noise.sample(&mut rng)[0]).collect();
        let var = xs.iter().map(|x| x * x).sum::<f32>() / xs.len() as f32;
        let expected = sigma * sigma * dt / (1.0 - (1.0 - theta * dt).powi(2));
        assert!((var / expected - 1.0).abs() < 0.2, "{var} {expected}");
        let lag1 = xs.windows(2).map(|w| w[0] * w[1]).sum::<f32>() / xs.len() as f32 / var;
        assert!(lag1 > 0.99, "{lag1}");
    }
}
