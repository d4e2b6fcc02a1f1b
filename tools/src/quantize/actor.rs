//! The float actor the quantizer starts from: the layers of a `snake_rl::Policy` (PyTorch's
//! `nn.Linear` layout, which snake-rl reads and writes as safetensors: `l1.weight` [H1, 6N-3],
//! `l1.bias` [H1], `l2.*`, `l3.weight` [N-1, H2], `l3.bias` [N-1]; ReLU after l1 and l2, tanh after
//! l3), checked against an N-module layout.

use snake_policy::{LAYERS, Layout};
use snake_rl::{ActorShape, Layer, Mlp, Policy};

use super::rng::Rng;

/// The actor of an N-module snake.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatActor {
    pub layout: Layout,
    pub layers: [Layer; LAYERS],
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
            let weight = draw(inputs * outputs);
            Layer { inputs, outputs, weight, bias: draw(outputs) }
        });
        Self { layout, layers }
    }

    /// Reads a policy file (snake-rl's checks: dtypes, shapes that chain) and checks its sizes
    /// against `layout`.
    pub fn from_safetensors(bytes: &[u8], layout: Layout) -> Result<Self, String> {
        let policy = Policy::from_safetensors(bytes).map_err(|e| e.to_string())?;
        if policy.shape != ActorShape::Dense {
            return Err(
                "a modular (shared) actor: the quantizer and the firmware's inference take a dense one"
                    .into(),
            );
        }
        let (inputs, outputs) = (policy.observation_len(), policy.action_len());
        if inputs != layout.observation_len() {
            return Err(format!(
                "l1.weight: {inputs} inputs, expected {} for N = {}",
                layout.observation_len(),
                layout.modules()
            ));
        }
        if outputs != layout.action_len() {
            return Err(format!(
                "l3.weight: {outputs} actions, expected {} for N = {}",
                layout.action_len(),
                layout.modules()
            ));
        }
        Ok(Self { layout, layers: policy.mlp.layers })
    }

    /// The tensors of the module docs.
    pub fn to_safetensors(&self) -> Result<Vec<u8>, String> {
        Policy::new(Mlp { layers: self.layers.clone() }).to_safetensors().map_err(|e| e.to_string())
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
