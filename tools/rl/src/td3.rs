//! TD3 (Fujimoto et al. 2018; thesis 4.4, algorithm 2), as Stable-Baselines3's `TD3.train` does it:
//! clipped double-Q targets, target policy smoothing, and actor and target updates every
//! `policy_delay` critic updates.

use crate::adam::Adam;
use crate::config::{Config, Td3Config};
use crate::critic::{BatchTensors, TwinCritic, autodiff, plain};
use crate::mlp::{Mlp, host, matrix};
use crate::replay::Batch;
use crate::rng::Rng;
use crate::{Losses, Sizes};

/// TD3's networks and optimiser state.
#[derive(Clone, Debug, PartialEq)]
pub struct Td3 {
    pub sizes: Sizes,
    pub config: Td3Config,
    /// The deterministic policy; its output goes through tanh.
    pub actor: Mlp,
    pub actor_target: Mlp,
    pub actor_adam: Adam,
    pub critic: TwinCritic,
    /// Critic updates so far; actor updates happen on multiples of `policy_delay`.
    pub updates: u64,
}

impl Td3 {
    pub fn new(sizes: Sizes, config: Td3Config, hidden: [usize; 2], rng: &mut Rng) -> Self {
        let actor = Mlp::new(config.actor.widths(sizes, hidden), rng);
        let critic = TwinCritic::new(sizes.observation, sizes.action, hidden, rng);
        let actor_adam = Adam::new(actor.params().map(Vec::len));
        Self { sizes, config, actor_target: actor.clone(), actor, actor_adam, critic, updates: 0 }
    }

    /// The deterministic action `tanh(actor(s))`.
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        self.config.actor.act(&self.actor, observation)
    }

    /// One gradient step of the critics, and of the actor and targets when due.
    pub fn update(&mut self, batch: &Batch, common: &Config, rng: &mut Rng) -> Losses {
        let (n, act) = (batch.size, self.sizes.action);
        let (sizes, shape) = (self.sizes, self.config.actor);
        let mut t = BatchTensors::new(batch, sizes.observation, act);
        if let Some(mask) = shape.mask(&batch.observations, n, sizes) {
            // Noise the replay holds on absent joints is no action: the critics never see it.
            let masked = batch.actions.iter().zip(&mask).map(|(a, m)| a * m).collect();
            t.actions = matrix(masked, n, act, &autodiff());
        }
        let c = &self.config;
        let smoothing: Vec<f32> = (0..n * act)
            .map(|_| (c.target_noise * rng.normal()).clamp(-c.target_noise_clip, c.target_noise_clip))
            .collect();
        let target_actor = self.actor_target.upload(&plain(), false);
        let mut next_actions = (shape.forward(&target_actor, &batch.next_observations, n, sizes, &plain())
            + matrix(smoothing, n, act, &plain()))
        .clamp(-1.0, 1.0);
        if let Some(mask) = shape.mask(&batch.next_observations, n, sizes) {
            next_actions = next_actions * matrix(mask, n, act, &plain());
        }
        let next_q = self.critic.target_min(t.next_observations.clone(), next_actions);
        let target = t.rewards.clone() + t.discounts.clone() * next_q;
        let critic = self.critic.update(&t, target, 1.0, c.learning_rate);
        self.updates += 1;
        let mut losses = Losses { critic, ..Losses::default() };
        if self.updates.is_multiple_of(c.policy_delay.max(1)) {
            let actor = self.actor.upload(&autodiff(), true);
            let actions = shape.forward(&actor, &batch.observations, n, sizes, &autodiff());
            let loss = self.critic.frozen(0, t.observations, actions).mean().neg();
            let grads = loss.backward();
            self.actor_adam.step(c.learning_rate, self.actor.params_mut(), &actor.gradients(&grads));
            self.critic.soft_update(common.tau);
            self.actor_target.soft_update(&self.actor, common.tau);
            losses.actor = host::<1>(loss).first().copied();
        }
        losses
    }
}
