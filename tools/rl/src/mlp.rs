//! The networks: input -> H1 ReLU -> H2 ReLU -> output, with no activation on the output (the
//! caller applies tanh or splits heads).
//!
//! Weights live on the host in PyTorch's `nn.Linear` layout (`weight` row-major [outputs][inputs]),
//! which is the layout the quantizer reads, what checkpoints store and what the pure-f32
//! [`Mlp::forward`] runs. An update uploads them as burn tensors (a copy of a few hundred
//! kilobytes at most, small beside the matrix products), lets burn's autodiff find the gradients,
//! and Adam applies them here; burn never owns state, so checkpoints and determinism stay simple.

use burn::tensor::{Device, Gradients, Tensor, TensorData, activation::relu};

use crate::rng::Rng;

/// Layers per network; the firmware's policy has the same three.
pub const LAYERS: usize = 3;

/// One affine layer `y = W x + b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub inputs: usize,
    pub outputs: usize,
    /// Row-major `[outputs][inputs]`.
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Layer {
    /// `W x + b`.
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        self.weight
            .chunks_exact(self.inputs)
            .zip(&self.bias)
            .map(|(row, b)| b + row.iter().zip(x).map(|(w, x)| w * x).sum::<f32>())
            .collect()
    }
}

/// A three-layer perceptron with ReLU between layers.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    pub layers: [Layer; LAYERS],
}

impl Mlp {
    /// PyTorch's default initialisation (what Stable-Baselines3's TD3 and SAC networks get):
    /// weights and biases uniform in ±1/sqrt(inputs).
    pub fn new(widths: [usize; LAYERS + 1], rng: &mut Rng) -> Self {
        let layers = std::array::from_fn(|l| {
            let (inputs, outputs) = (widths[l], widths[l + 1]);
            let bound = 1.0 / (inputs as f32).sqrt();
            let mut draw = |n: usize| (0..n).map(|_| rng.symmetric() * bound).collect::<Vec<_>>();
            let weight = draw(inputs * outputs);
            Layer { inputs, outputs, weight, bias: draw(outputs) }
        });
        Self { layers }
    }

    /// [inputs, H1, H2, outputs].
    pub fn widths(&self) -> [usize; LAYERS + 1] {
        let [a, b, c] = &self.layers;
        [a.inputs, a.outputs, b.outputs, c.outputs]
    }

    /// The raw output for one input, in plain f32 (no tensor library).
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        let [a, b, c] = &self.layers;
        let relu = |v: Vec<f32>| v.into_iter().map(|x| x.max(0.0)).collect::<Vec<_>>();
        c.forward(&relu(b.forward(&relu(a.forward(x)))))
    }

    /// Parameters in a fixed order (l1.weight, l1.bias, l2.weight, ...), the order of gradients and
    /// of the optimiser's moments.
    pub(crate) fn params(&self) -> impl Iterator<Item = &Vec<f32>> {
        self.layers.iter().flat_map(|l| [&l.weight, &l.bias])
    }

    pub(crate) fn params_mut(&mut self) -> impl Iterator<Item = &mut Vec<f32>> {
        self.layers.iter_mut().flat_map(|l| [&mut l.weight, &mut l.bias])
    }

    /// Polyak averaging of a target network: `self <- tau source + (1 - tau) self`.
    pub(crate) fn soft_update(&mut self, source: &Mlp, tau: f32) {
        for (t, s) in self.params_mut().zip(source.params()) {
            for (t, s) in t.iter_mut().zip(s) {
                *t += tau * (s - *t);
            }
        }
    }

    /// The weights as tensors on `device`; `track` marks them as leaves whose gradients are wanted.
    pub(crate) fn upload(&self, device: &Device, track: bool) -> Net {
        let leaf = |t: Tensor<2>| if track { t.require_grad() } else { t };
        let tensors = |f: fn(&Layer) -> (Vec<f32>, [usize; 2])| {
            std::array::from_fn(|l| {
                let (data, shape) = f(&self.layers[l]);
                leaf(Tensor::from_data(TensorData::new(data, shape), device))
            })
        };
        Net {
            weight: tensors(|l| (l.weight.clone(), [l.outputs, l.inputs])),
            bias: tensors(|l| (l.bias.clone(), [1, l.outputs])),
        }
    }
}

/// An [`Mlp`] uploaded for one update.
pub(crate) struct Net {
    weight: [Tensor<2>; LAYERS],
    /// [1, outputs], broadcast over the batch.
    bias: [Tensor<2>; LAYERS],
}

impl Net {
    /// [batch, inputs] -> [batch, outputs].
    pub(crate) fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        for (l, (w, b)) in self.weight.iter().zip(&self.bias).enumerate() {
            x = x.matmul(w.clone().transpose()) + b.clone();
            if l + 1 < LAYERS {
                x = relu(x);
            }
        }
        x
    }

    /// The gradients of the tracked weights, in [`Mlp::params`] order.
    pub(crate) fn gradients(&self, grads: &Gradients) -> Vec<Vec<f32>> {
        self.weight
            .iter()
            .zip(&self.bias)
            .flat_map(|(w, b)| [w, b])
            .map(|p| match p.grad(grads) {
                Some(g) => host(g),
                // A parameter the loss does not reach (none in these losses) has zero gradient.
                None => vec![0.0; p.shape().num_elements()],
            })
            .collect()
    }
}

/// A tensor's values on the host.
pub(crate) fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    // Flex tensors are f32 in host memory: the read-back cannot fail.
    #[allow(clippy::expect_used)]
    t.try_into_vec_as::<f32>().expect("flex f32 tensors read back")
}

/// A host matrix as a tensor.
pub(crate) fn matrix(data: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data, [rows, cols]), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensor_forward_matches_host_forward() {
        let mlp = Mlp::new([5, 7, 6, 3], &mut Rng::new(3));
        let x: Vec<f32> = (0..10).map(|i| (i as f32 * 0.37).sin()).collect();
        let net = mlp.upload(&Device::flex(), false);
        let out = host(net.forward(matrix(x.clone(), 2, 5, &Device::flex())));
        let expected: Vec<f32> = x.chunks(5).flat_map(|x| mlp.forward(x)).collect();
        for (a, b) in out.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-5, "{out:?} {expected:?}");
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let mut mlp = Mlp::new([3, 4, 4, 2], &mut Rng::new(5));
        let x = vec![0.3, -0.8, 0.5, 0.1, 0.9, -0.4];
        let loss_of = |mlp: &Mlp| x.chunks(3).flat_map(|x| mlp.forward(x)).map(|y| y * y).sum::<f32>();
        let device = Device::flex().autodiff();
        let net = mlp.upload(&device, true);
        let grads = net.forward(matrix(x.clone(), 2, 3, &device)).square().sum().backward();
        let analytic = net.gradients(&grads);
        let h = 1e-2;
        for (p, g) in [(0, 5), (1, 1), (4, 3), (5, 0)] {
            let base = loss_of(&mlp);
            let nudge = |mlp: &mut Mlp, by: f32| mlp.params_mut().nth(p).into_iter().for_each(|v| v[g] += by);
            nudge(&mut mlp, h);
            let numeric = (loss_of(&mlp) - base) / h;
            nudge(&mut mlp, -h);
            assert!((numeric - analytic[p][g]).abs() < 2e-2 * (1.0 + numeric.abs()), "{p} {g}");
        }
    }
}
