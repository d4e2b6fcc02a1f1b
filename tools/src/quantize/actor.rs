//! The float actor the quantizer starts from: PyTorch's `nn.Linear` layout, stored in safetensors.
//!
//! Tensors (f32, little-endian): `l1.weight` [H1, 6N-3], `l1.bias` [H1], `l2.weight` [H2, H1],
//! `l2.bias` [H2], `l3.weight` [N-1, H2], `l3.bias` [N-1]. ReLU after l1 and l2, tanh after l3.

use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use snake_policy::{LAYERS, Layout};

use super::rng::Rng;

/// One float layer: `y = W x + b`, `W` row-major [outputs][inputs].
#[derive(Clone, Debug, PartialEq)]
pub struct FloatLayer {
    pub inputs: usize,
    pub outputs: usize,
    pub weights: Vec<f32>,
    pub bias: Vec<f32>,
}

impl FloatLayer {
    fn forward(&self, x: &[f32]) -> Vec<f32> {
        self.weights
            .chunks_exact(self.inputs)
            .zip(&self.bias)
            .map(|(row, b)| b + row.iter().zip(x).map(|(w, x)| w * x).sum::<f32>())
            .collect()
    }
}

/// The actor of an N-module snake.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatActor {
    pub layout: Layout,
    pub layers: [FloatLayer; LAYERS],
}

fn name(layer: usize, what: &str) -> String {
    format!("l{}.{what}", layer + 1)
}

impl FloatActor {
    /// PyTorch's default initialisation: weights and biases uniform in ±1/sqrt(inputs).
    pub fn random(layout: Layout, hidden: [usize; 2], seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let widths = [layout.observation_len(), hidden[0], hidden[1], layout.action_len()];
        let layers = std::array::from_fn(|l| {
            let (inputs, outputs) = (widths[l], widths[l + 1]);
            let bound = 1.0 / (inputs as f32).sqrt();
            let mut draw = |n: usize| (0..n).map(|_| rng.symmetric() * bound).collect::<Vec<_>>();
            let weights = draw(inputs * outputs);
            FloatLayer { inputs, outputs, weights, bias: draw(outputs) }
        });
        Self { layout, layers }
    }

    /// Reads the tensors of the module docs, checking dtypes and shapes against `layout`.
    pub fn from_safetensors(bytes: &[u8], layout: Layout) -> Result<Self, String> {
        let tensors = SafeTensors::deserialize(bytes).map_err(|e| format!("safetensors: {e}"))?;
        let read = |n: &str, shape: &[usize]| -> Result<Vec<f32>, String> {
            let t = tensors.tensor(n).map_err(|e| format!("{n}: {e}"))?;
            if t.dtype() != Dtype::F32 || t.shape() != shape {
                return Err(format!("{n}: {:?} {:?}, expected F32 {shape:?}", t.dtype(), t.shape()));
            }
            Ok(t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
        };
        let mut inputs = layout.observation_len();
        let mut layers = Vec::with_capacity(LAYERS);
        for l in 0..LAYERS {
            let bias_name = name(l, "bias");
            let outputs = tensors
                .tensor(&bias_name)
                .map_err(|e| format!("{bias_name}: {e}"))?
                .shape()
                .first()
                .copied()
                .unwrap_or(0);
            let weights = read(&name(l, "weight"), &[outputs, inputs])?;
            let bias = read(&bias_name, &[outputs])?;
            layers.push(FloatLayer { inputs, outputs, weights, bias });
            inputs = outputs;
        }
        if inputs != layout.action_len() {
            return Err(format!(
                "{} actions, expected {} for N = {}",
                inputs,
                layout.action_len(),
                layout.modules()
            ));
        }
        let layers = layers.try_into().map_err(|_| "layer count".to_string())?;
        Ok(Self { layout, layers })
    }

    /// The tensors of the module docs.
    pub fn to_safetensors(&self) -> Result<Vec<u8>, String> {
        let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = self
            .layers
            .iter()
            .enumerate()
            .flat_map(|(l, layer)| {
                let le = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
                [
                    (name(l, "weight"), vec![layer.outputs, layer.inputs], le(&layer.weights)),
                    (name(l, "bias"), vec![layer.outputs], le(&layer.bias)),
                ]
            })
            .collect();
        let views = bytes
            .iter()
            .map(|(n, shape, data)| Ok((n.as_str(), TensorView::new(Dtype::F32, shape.clone(), data)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()
            .map_err(|e| e.to_string())?;
        safetensors::serialize(views, None).map_err(|e| e.to_string())
    }

    /// Every layer's output (after its activation) for a normalised observation.
    pub fn activations(&self, observation: &[f32]) -> [Vec<f32>; LAYERS] {
        let mut x = observation.to_vec();
        std::array::from_fn(|l| {
            let y = self.layers[l].forward(&x);
            let y: Vec<f32> = if l + 1 < LAYERS {
                y.into_iter().map(|v| v.max(0.0)).collect()
            } else {
                y.into_iter().map(f32::tanh).collect()
            };
            x = y.clone();
            y
        })
    }

    /// The actions in [-1, 1] for a normalised observation.
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        let [_, _, actions] = self.activations(observation);
        actions
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safetensors_round_trip_and_shape_checks() {
        let five = Layout::new(5).unwrap();
        let actor = FloatActor::random(five, [8, 6], 3);
        let bytes = actor.to_safetensors().unwrap();
        assert_eq!(FloatActor::from_safetensors(&bytes, five).unwrap(), actor);
        let err = FloatActor::from_safetensors(&bytes, Layout::new(6).unwrap()).unwrap_err();
        assert!(err.contains("l1.weight"), "{err}");
        assert!(FloatActor::from_safetensors(&bytes[..bytes.len() - 1], five).is_err());
    }
}
