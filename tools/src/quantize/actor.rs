//! The float actor the quantizer starts from: the layers of a `snake_rl::Policy` (PyTorch's
//! `nn.Linear` layout, which snake-rl reads and writes as safetensors: `l1.weight` [H1, inputs],
//! `l1.bias` [H1], `l2.*`, `l3.weight` [outputs, H2], `l3.bias` [outputs]; ReLU after l1 and l2, tanh
//! after l3). A dense actor reads an N-module robot's whole observation (6N-3 inputs, N-1 outputs); a
//! shared one reads one joint's window of the modular observation (`snake_policy::modular`, 43 inputs,
//! or 48 with the joints' fault flags; 1 output) and runs once per joint on a robot of any length.

use snake_policy::modular::{self, Context, Window};
use snake_policy::residual::Base;
use snake_policy::{LAYERS, Layout};
use snake_rl::{ActorShape, Layer, Mlp, Policy};

use super::rng::Rng;

/// What an actor's network reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// The whole observation of this robot.
    Dense(Layout),
    /// One joint's window ([`Window::SHARED`]), on any robot.
    Shared(Window),
}

/// A trained or random actor.
#[derive(Clone, Debug, PartialEq)]
pub struct FloatActor {
    pub input: Input,
    pub layers: [Layer; LAYERS],
    /// A residual actor's base, which its blob carries.
    pub base: Option<Base>,
}

/// The metadata key of a residual actor's base, its value the base as JSON.
pub const RESIDUAL_TAG: &str = "residual";

/// A residual actor's base from a policy file's metadata, if it has one.
pub fn residual_base(policy: &Policy) -> Result<Option<Base>, String> {
    let Some(json) = policy.tags.get(RESIDUAL_TAG) else { return Ok(None) };
    let base: Base = serde_json::from_str(json).map_err(|e| format!("the residual base {json}: {e}"))?;
    base.validate().map_err(|_| format!("the residual base {base:?} is out of range"))?;
    Ok(Some(base))
}

/// `policy` residual over `base`: the base in its metadata.
pub fn with_residual_base(mut policy: Policy, base: Option<Base>) -> Result<Policy, String> {
    match base {
        Some(base) => {
            let json = serde_json::to_string(&base).map_err(|e| e.to_string())?;
            policy.tags.insert(RESIDUAL_TAG.into(), json);
        }
        None => {
            policy.tags.remove(RESIDUAL_TAG);
        }
    }
    Ok(policy)
}

/// A normalised observation, as `snake_env` gives it, with the context it was made in
/// (`SnakeEnv::context`: the joints flagged, the clock).
pub type Seen = (Vec<f32>, Context);

/// Normalised observations of one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Observations {
    pub layout: Layout,
    pub values: Vec<Seen>,
}

impl FloatActor {
    /// PyTorch's default initialisation: weights and biases uniform in ±1/sqrt(inputs).
    pub fn random(input: Input, hidden: [usize; 2], seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let (first, last) = match input {
            Input::Dense(layout) => (layout.observation_len(), layout.action_len()),
            Input::Shared(window) => (window.inputs(), 1),
        };
        let widths = [first, hidden[0], hidden[1], last];
        let layers = std::array::from_fn(|l| {
            let (inputs, outputs) = (widths[l], widths[l + 1]);
            let bound = 1.0 / (inputs as f32).sqrt();
            let mut draw = |n: usize| (0..n).map(|_| rng.symmetric() * bound).collect::<Vec<_>>();
            let weight = draw(inputs * outputs);
            Layer { inputs, outputs, weight, bias: draw(outputs) }
        });
        Self { input, layers, base: None }
    }

    /// Reads a policy file (snake-rl's checks: dtypes, shapes that chain, the actor's shape) and
    /// checks a dense actor's sizes against `layout`; a shared actor must read one of this crate's
    /// windows.
    pub fn from_safetensors(bytes: &[u8], layout: Layout) -> Result<Self, String> {
        let policy = Policy::from_safetensors(bytes).map_err(|e| e.to_string())?;
        let base = residual_base(&policy)?;
        let (inputs, outputs) = (policy.observation_len(), policy.action_len());
        let input = match policy.shape {
            ActorShape::Shared(window) if Window::SHARED.contains(&window) => Input::Shared(window),
            ActorShape::Shared(window) => {
                return Err(format!(
                    "a shared actor over windows {window:?}; the firmware reads {:?}",
                    Window::SHARED
                ));
            }
            ActorShape::Dense if inputs != layout.observation_len() => {
                return Err(format!(
                    "l1.weight: {inputs} inputs, expected {} for N = {}",
                    layout.observation_len(),
                    layout.modules()
                ));
            }
            ActorShape::Dense if outputs != layout.action_len() => {
                return Err(format!(
                    "l3.weight: {outputs} actions, expected {} for N = {}",
                    layout.action_len(),
                    layout.modules()
                ));
            }
            ActorShape::Dense => Input::Dense(layout),
        };
        Ok(Self { input, layers: policy.mlp.layers, base })
    }

    /// The tensors of the module docs, with the actor's shape in the metadata.
    pub fn to_safetensors(&self) -> Result<Vec<u8>, String> {
        let shape = match self.input {
            Input::Dense(_) => ActorShape::Dense,
            Input::Shared(window) => ActorShape::Shared(window),
        };
        let policy = Policy::with_shape(Mlp { layers: self.layers.clone() }, shape);
        with_residual_base(policy, self.base)?.to_safetensors().map_err(|e| e.to_string())
    }

    /// Why the actor does not run on `layout`'s robot, if it does not.
    pub fn misfit(&self, layout: Layout) -> Option<String> {
        match self.input {
            Input::Dense(own) if own != layout => {
                Some(format!("a dense actor for {} modules, not {}", own.modules(), layout.modules()))
            }
            _ => None,
        }
    }

    /// The network's inputs for one normalised observation of `layout`'s robot in `context`: the
    /// observation itself, or each joint's window.
    pub fn inputs(&self, layout: Layout, observation: &[f32], context: Context) -> Vec<Vec<f32>> {
        match self.input {
            Input::Dense(_) => vec![observation.to_vec()],
            Input::Shared(window) => {
                let rows = modular::observe(window, layout, observation, context, 0).unwrap_or_default();
                (0..layout.action_len())
                    .map(|joint| {
                        let mut inputs = vec![0.0; window.inputs()];
                        window.gather(&rows, joint, &mut inputs);
                        inputs
                    })
                    .collect()
            }
        }
    }

    /// Every layer's output (after its activation) for one network input.
    pub fn activations(&self, input: &[f32]) -> [Vec<f32>; LAYERS] {
        let mut x = input.to_vec();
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

    /// The actions in [-1, 1] for a normalised observation of `layout`'s robot in `context`.
    pub fn act(&self, layout: Layout, observation: &[f32], context: Context) -> Vec<f32> {
        self.inputs(layout, observation, context)
            .iter()
            .flat_map(|input| {
                let [_, _, actions] = self.activations(input);
                actions
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safetensors_round_trip_and_shape_checks() {
        let five = Layout::new(5).unwrap();
        let actor = FloatActor::random(Input::Dense(five), [8, 6], 3);
        let bytes = actor.to_safetensors().unwrap();
        assert_eq!(FloatActor::from_safetensors(&bytes, five).unwrap(), actor);
        let err = FloatActor::from_safetensors(&bytes, Layout::new(6).unwrap()).unwrap_err();
        assert!(err.contains("l1.weight"), "{err}");
        assert!(FloatActor::from_safetensors(&bytes[..bytes.len() - 1], five).is_err());
        for window in Window::SHARED {
            let shared = FloatActor::random(Input::Shared(window), [8, 6], 3);
            let bytes = shared.to_safetensors().unwrap();
            assert_eq!(FloatActor::from_safetensors(&bytes, Layout::new(11).unwrap()).unwrap(), shared);
        }
        let residual = FloatActor {
            base: Some(Base::SERPENOID),
            ..FloatActor::random(Input::Shared(Window::CLOCK), [8, 6], 4)
        };
        let bytes = residual.to_safetensors().unwrap();
        assert_eq!(FloatActor::from_safetensors(&bytes, five).unwrap(), residual, "the base is kept");
        let mut policy = Policy::from_safetensors(&bytes).unwrap();
        policy.tags.insert(RESIDUAL_TAG.into(), r#"{"amplitude_deg":30.0,"kp":-1.0,"kd":1.0}"#.into());
        let err = FloatActor::from_safetensors(&policy.to_safetensors().unwrap(), five).unwrap_err();
        assert!(err.contains("out of range"), "{err}");
    }

    /// The quantizer's shared actor is the trainer's: the same actions on any length.
    #[test]
    fn a_shared_actor_acts_as_snake_rl_runs_it_on_any_length() {
        let context = Context { flagged: snake_policy::modular::Flagged(0b1001), tick: 41 };
        for (n, window) in [(5u8, Window::SNAKE), (8, Window::FAULTS), (13, Window::CLOCK)] {
            let actor = FloatActor::random(Input::Shared(window), [16, 16], 4);
            let policy = Policy::from_safetensors(&actor.to_safetensors().unwrap()).unwrap();
            let layout = Layout::new(n).unwrap();
            let obs: Vec<f32> =
                (0..layout.observation_len()).map(|i| ((i * 37) % 19) as f32 / 9.5 - 1.0).collect();
            let rows = modular::observe(window, layout, &obs, context, 12).unwrap();
            let (ours, theirs) = (actor.act(layout, &obs, context), policy.act(&rows));
            assert_eq!(ours.len(), layout.action_len());
            ours.iter().zip(&theirs).for_each(|(a, b)| assert!((a - b).abs() < 1e-6, "{n}: {a} {b}"));
            assert!(theirs[ours.len()..].iter().all(|&a| a == 0.0), "padding acts 0");
        }
    }
}
