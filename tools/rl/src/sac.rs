//! SAC (Haarnoja et al. 2018; thesis 4.3, algorithm 1) as Stable-Baselines3's `SAC.train` does it:
//! a tanh-squashed Gaussian policy, twin soft Q critics with targets, and the temperature α tuned
//! towards a target entropy (eq. 4.9).

use burn::tensor::{Device, Tensor};

use crate::adam::Adam;
use crate::config::{Config, SacConfig};
use crate::critic::{BatchTensors, TwinCritic, autodiff, plain};
use crate::mlp::{Mlp, host, matrix};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::{Losses, Sizes};

/// SB3's bounds on the policy's log standard deviation.
const LOG_STD_MIN: f32 = -20.0;
const LOG_STD_MAX: f32 = 2.0;
/// Keeps `log(1 - tanh(u)^2)` finite where tanh saturates (SB3's epsilon).
const SQUASH_EPS: f32 = 1e-6;

/// SAC's networks and optimiser state.
#[derive(Clone, Debug, PartialEq)]
pub struct Sac {
    pub sizes: Sizes,
    pub config: SacConfig,
    /// One trunk, two heads: outputs `[0, action)` are the mean, `[action, 2 action)` the log-std.
    pub actor: Mlp,
    pub actor_adam: Adam,
    pub critic: TwinCritic,
    pub log_alpha: f32,
    pub alpha_adam: Adam,
    pub updates: u64,
}

/// Actions `tanh(mean + std * noise)` and their log-probabilities [batch, 1] under the squashed
/// Gaussian, for the network output `out` [batch, 2 action].
fn squashed(out: Tensor<2>, noise: Tensor<2>, action: usize) -> (Tensor<2>, Tensor<2>) {
    let mean = out.clone().narrow(1, 0, action);
    let log_std = out.narrow(1, action, action).clamp(LOG_STD_MIN, LOG_STD_MAX);
    let actions = (mean + log_std.clone().exp() * noise.clone()).tanh();
    let half_log_tau = 0.5 * std::f32::consts::TAU.ln();
    let gaussian =
        (noise.square().mul_scalar(-0.5) - log_std).sum_dim(1).sub_scalar(half_log_tau * action as f32);
    let jacobian = actions.clone().square().neg().add_scalar(1.0 + SQUASH_EPS).log().sum_dim(1);
    (actions, gaussian - jacobian)
}

impl Sac {
    pub fn new(sizes: Sizes, config: SacConfig, hidden: [usize; 2], rng: &mut Rng) -> Self {
        let actor = Mlp::new([sizes.observation, hidden[0], hidden[1], 2 * sizes.action], rng);
        let critic = TwinCritic::new(sizes.observation, sizes.action, hidden, rng);
        let actor_adam = Adam::new(actor.params().map(Vec::len));
        let log_alpha = config.initial_alpha.max(f32::MIN_POSITIVE).ln();
        let alpha_adam = Adam::new([1].into_iter());
        Self { sizes, config, actor, actor_adam, critic, log_alpha, alpha_adam, updates: 0 }
    }

    /// The deterministic action `tanh(mean)`.
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        let out = self.actor.forward(observation);
        out.iter().take(self.sizes.action).map(|m| m.tanh()).collect()
    }

    /// An action sampled from the policy, for exploration.
    pub fn sample(&self, observation: &[f32], rng: &mut Rng) -> Vec<f32> {
        let out = self.actor.forward(observation);
        let (mean, log_std) = out.split_at(self.sizes.action.min(out.len()));
        mean.iter()
            .zip(log_std)
            .map(|(m, s)| (m + s.clamp(LOG_STD_MIN, LOG_STD_MAX).exp() * rng.normal()).tanh())
            .collect()
    }

    pub fn alpha(&self) -> f32 {
        self.log_alpha.exp()
    }

    fn target_entropy(&self) -> f32 {
        self.config.target_entropy.unwrap_or(-(self.sizes.action as f32))
    }

    /// One gradient step of temperature, critics and actor, then the targets.
    pub fn update(&mut self, batch: &Batch, common: &Config, rng: &mut Rng) -> Losses {
        let (n, act) = (batch.size, self.sizes.action);
        let t = BatchTensors::new(batch, self.sizes.observation, act);
        let lr = self.config.learning_rate;
        let mut normal =
            |device: Device| matrix((0..n * act).map(|_| rng.normal()).collect(), n, act, &device);

        let actor = self.actor.upload(&autodiff(), true);
        let (actions, log_prob) = squashed(actor.forward(t.observations.clone()), normal(autodiff()), act);
        // SB3 uses the temperature from before this step's update in the losses below.
        let alpha = self.alpha();
        let mut losses = Losses::default();
        if self.config.learn_alpha {
            let lp = host(log_prob.clone().inner());
            let excess = lp.iter().map(|l| l + self.target_entropy()).sum::<f32>() / n.max(1) as f32;
            let mut p = vec![self.log_alpha];
            self.alpha_adam.step(lr, std::iter::once(&mut p), &[vec![-excess]]);
            losses.alpha_loss = Some(-self.log_alpha * excess);
            self.log_alpha = p.first().copied().unwrap_or(self.log_alpha);
        }

        let next_out = self.actor.upload(&plain(), false).forward(t.next_observations.clone());
        let (next_actions, next_log_prob) = squashed(next_out, normal(plain()), act);
        let next_q = self.critic.target_min(t.next_observations.clone(), next_actions)
            - next_log_prob.mul_scalar(alpha);
        let target = t.rewards.clone() + t.discounts.clone() * next_q;
        losses.critic = self.critic.update(&t, target, 0.5, lr);

        let q = self.critic.frozen(0, t.observations.clone(), actions.clone()).min_pair(self.critic.frozen(
            1,
            t.observations,
            actions,
        ));
        let loss = (log_prob.mul_scalar(alpha) - q).mean();
        let grads = loss.backward();
        self.actor_adam.step(lr, self.actor.params_mut(), &actor.gradients(&grads));
        self.critic.soft_update(common.tau);
        self.updates += 1;
        losses.actor = host::<1>(loss).first().copied();
        losses.alpha = Some(self.alpha());
        losses
    }
}
