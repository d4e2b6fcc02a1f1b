//! The twin Q networks both algorithms share: Q(s, a) -> 1, two of them with target copies, and
//! the clipped double-Q target `min(Q1', Q2')`.

use burn::tensor::{Device, Tensor};

use crate::adam::Adam;
use crate::mlp::{Mlp, host, matrix};
use crate::replay::Batch;
use crate::rng::Rng;

/// A minibatch as tensors: what the losses differentiate through lives on the autodiff device,
/// what only feeds targets on the plain one (no tape recorded for it).
pub(crate) struct BatchTensors {
    pub observations: Tensor<2>,
    pub actions: Tensor<2>,
    pub next_observations: Tensor<2>,
    pub rewards: Tensor<2>,
    pub discounts: Tensor<2>,
}

pub(crate) fn plain() -> Device {
    Device::flex()
}

pub(crate) fn autodiff() -> Device {
    Device::flex().autodiff()
}

impl BatchTensors {
    pub(crate) fn new(batch: &Batch, observation_len: usize, action_len: usize) -> Self {
        let n = batch.size;
        Self {
            observations: matrix(batch.observations.clone(), n, observation_len, &autodiff()),
            actions: matrix(batch.actions.clone(), n, action_len, &autodiff()),
            next_observations: matrix(batch.next_observations.clone(), n, observation_len, &plain()),
            rewards: matrix(batch.rewards.clone(), n, 1, &plain()),
            discounts: matrix(batch.discounts.clone(), n, 1, &plain()),
        }
    }
}

/// Two critics, their targets and one optimiser over both (as Stable-Baselines3 has it).
#[derive(Clone, Debug, PartialEq)]
pub struct TwinCritic {
    pub nets: [Mlp; 2],
    pub targets: [Mlp; 2],
    pub adam: Adam,
}

impl TwinCritic {
    pub(crate) fn new(observation_len: usize, action_len: usize, hidden: [usize; 2], rng: &mut Rng) -> Self {
        let widths = [observation_len + action_len, hidden[0], hidden[1], 1];
        let nets = [Mlp::new(widths, rng), Mlp::new(widths, rng)];
        let adam = Adam::new(nets.iter().flat_map(Mlp::params).map(Vec::len));
        Self { targets: nets.clone(), nets, adam }
    }

    /// `min(Q1'(s', a'), Q2'(s', a'))` on the plain device.
    pub(crate) fn target_min(&self, next_observations: Tensor<2>, next_actions: Tensor<2>) -> Tensor<2> {
        let input = Tensor::cat(vec![next_observations, next_actions], 1);
        let [a, b] = &self.targets;
        let q1 = a.upload(&plain(), false).forward(input.clone());
        q1.min_pair(b.upload(&plain(), false).forward(input))
    }

    /// One descent step on `scale * sum_i mean((Q_i(s, a) - y)^2)`; returns that loss.
    pub(crate) fn update(&mut self, batch: &BatchTensors, target: Tensor<2>, scale: f32, lr: f32) -> f32 {
        let input = Tensor::cat(vec![batch.observations.clone(), batch.actions.clone()], 1);
        let nets = self.nets.each_ref().map(|n| n.upload(&autodiff(), true));
        let [a, b] = &nets;
        let error = |q: Tensor<2>| (q - target.clone()).square().mean();
        let loss = (error(a.forward(input.clone())) + error(b.forward(input))).mul_scalar(scale);
        let grads = loss.backward();
        let gradients: Vec<Vec<f32>> = nets.iter().flat_map(|n| n.gradients(&grads)).collect();
        let [x, y] = &mut self.nets;
        self.adam.step(lr, x.params_mut().chain(y.params_mut()), &gradients);
        host(loss).first().copied().unwrap_or(f32::NAN)
    }

    /// `Q_net(s, a)` with the weights frozen, for the actor's loss: gradients flow to `actions`
    /// only.
    pub(crate) fn frozen(&self, net: usize, observations: Tensor<2>, actions: Tensor<2>) -> Tensor<2> {
        let input = Tensor::cat(vec![observations, actions], 1);
        self.nets[net % 2].upload(&autodiff(), false).forward(input)
    }

    pub(crate) fn soft_update(&mut self, tau: f32) {
        for (t, n) in self.targets.iter_mut().zip(&self.nets) {
            t.soft_update(n, tau);
        }
    }
}
