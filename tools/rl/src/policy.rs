//! The trained deterministic actor: what `snake eval` runs and the quantizer reads.
//!
//! Export layout (tools/src/quantize/actor.rs reads it): safetensors, f32 little-endian,
//! `l1.weight` [H1, obs], `l1.bias` [H1], `l2.weight` [H2, H1], `l2.bias` [H2], `l3.weight`
//! [act, H2], `l3.bias` [act]; ReLU after l1 and l2, tanh after l3. For SAC, l3 is the mean head.
//!
//! A shared actor ([`ActorShape::Shared`]) has the same tensors with `l1` over one joint's window
//! and `l3` of one output, and says so in the file's metadata: `actor` = `shared`, and `row`,
//! `reach`, `body` its window. A file without `actor` is dense. Other metadata entries are the
//! caller's ([`Policy::tags`]), kept through a round trip.

use std::collections::{BTreeMap, HashMap};

use safetensors::{Dtype, SafeTensors, tensor::TensorView};

use crate::actor::{ActorShape, Window};
use crate::mlp::{LAYERS, Layer, Mlp};

/// `action = tanh(l3(relu(l2(relu(l1(observation))))))`, in plain f32, over the whole observation
/// or, for a shared actor, over each joint's window.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    pub mlp: Mlp,
    pub shape: ActorShape,
    /// Metadata the caller attaches (the snake tools': a residual actor's base).
    pub tags: BTreeMap<String, String>,
}

/// Why a policy file was refused.
#[derive(Debug)]
pub enum PolicyError {
    /// Not a safetensors file.
    Format(safetensors::SafeTensorError),
    /// The metadata names an actor shape this crate does not know, or one its tensors do not fit.
    Shape(String),
    /// A tensor is missing, not f32, or of a shape that does not chain with the others.
    Tensor { name: String, problem: String },
}

impl std::fmt::Display for PolicyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Format(e) => write!(f, "not a safetensors policy: {e}"),
            Self::Shape(e) => write!(f, "policy shape: {e}"),
            Self::Tensor { name, problem } => write!(f, "policy tensor {name}: {problem}"),
        }
    }
}

impl std::error::Error for PolicyError {}

fn name(layer: usize, what: &str) -> String {
    format!("l{}.{what}", layer + 1)
}

fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Policy {
    /// A dense actor.
    pub fn new(mlp: Mlp) -> Self {
        Self::with_shape(mlp, ActorShape::Dense)
    }

    pub fn with_shape(mlp: Mlp, shape: ActorShape) -> Self {
        Self { mlp, shape, tags: BTreeMap::new() }
    }

    /// The first `action` outputs of a two-headed actor (SAC's mean head).
    pub fn mean_head(actor: &Mlp, action: usize) -> Self {
        let mut mlp = actor.clone();
        if let Some(last) = mlp.layers.last_mut() {
            let action = action.min(last.outputs);
            last.weight.truncate(action * last.inputs);
            last.bias.truncate(action);
            last.outputs = action;
        }
        Self::new(mlp)
    }

    /// The network's inputs: the observation's length for a dense actor, a window's for a shared.
    pub fn observation_len(&self) -> usize {
        self.mlp.widths()[0]
    }

    /// The network's outputs: the actions of a dense actor, 1 for a shared one.
    pub fn action_len(&self) -> usize {
        self.mlp.widths()[LAYERS]
    }

    /// The action for one observation, each component in [-1, 1] (a shared actor's: one per row).
    pub fn act(&self, observation: &[f32]) -> Vec<f32> {
        self.shape.act(&self.mlp, observation)
    }

    /// The tensors of the module docs.
    pub fn to_safetensors(&self) -> Result<Vec<u8>, safetensors::SafeTensorError> {
        let data: Vec<(String, Vec<usize>, Vec<u8>)> = (self.mlp.layers.iter().enumerate())
            .flat_map(|(l, layer)| {
                [
                    (name(l, "weight"), vec![layer.outputs, layer.inputs], le_bytes(&layer.weight)),
                    (name(l, "bias"), vec![layer.outputs], le_bytes(&layer.bias)),
                ]
            })
            .collect();
        let views = data
            .iter()
            .map(|(n, shape, bytes)| Ok((n.as_str(), TensorView::new(Dtype::F32, shape.clone(), bytes)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()?;
        crate::canonical::serialize(views, metadata(self.shape, &self.tags))
    }

    /// Reads the tensors of the module docs; the widths come from the file.
    pub fn from_safetensors(bytes: &[u8]) -> Result<Self, PolicyError> {
        let tensors = SafeTensors::deserialize(bytes).map_err(PolicyError::Format)?;
        let mut layers = Vec::with_capacity(LAYERS);
        let mut inputs = None;
        for l in 0..LAYERS {
            let weight = read(&tensors, &name(l, "weight"))?;
            let (outputs, layer_inputs) = match weight.0.as_slice() {
                [o, i] if inputs.is_none_or(|n| n == *i) => (*o, *i),
                shape => return Err(bad(&name(l, "weight"), format!("shape {shape:?} does not chain"))),
            };
            let bias = read(&tensors, &name(l, "bias"))?;
            if bias.0 != [outputs] {
                return Err(bad(&name(l, "bias"), format!("shape {:?}, expected [{outputs}]", bias.0)));
            }
            layers.push(Layer { inputs: layer_inputs, outputs, weight: weight.1, bias: bias.1 });
            inputs = Some(outputs);
        }
        let layers = layers.try_into().map_err(|_| bad("l1", "layer count".into()))?;
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(PolicyError::Format)?;
        let mlp = Mlp { layers };
        let shape = shape(header.metadata().as_ref(), &mlp)?;
        let tags = header
            .metadata()
            .iter()
            .flatten()
            .filter(|(k, _)| !SHAPE_KEYS.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        Ok(Self { mlp, shape, tags })
    }
}

/// The metadata keys of the actor's shape.
const SHAPE_KEYS: [&str; 4] = ["actor", "row", "reach", "body"];

fn metadata(shape: ActorShape, tags: &BTreeMap<String, String>) -> Option<HashMap<String, String>> {
    let shape = match shape {
        ActorShape::Dense => Vec::new(),
        ActorShape::Shared(w) => {
            let values = [String::from("shared"), w.row.to_string(), w.reach.to_string(), w.body.to_string()];
            SHAPE_KEYS.iter().map(|k| k.to_string()).zip(values).collect()
        }
    };
    let tags =
        tags.iter().filter(|(k, _)| !SHAPE_KEYS.contains(&k.as_str())).map(|(k, v)| (k.clone(), v.clone()));
    let all: HashMap<String, String> = shape.into_iter().chain(tags).collect();
    (!all.is_empty()).then_some(all)
}

fn shape(metadata: Option<&HashMap<String, String>>, mlp: &Mlp) -> Result<ActorShape, PolicyError> {
    let get = |key: &str| metadata.and_then(|m| m.get(key));
    match get("actor").map(String::as_str) {
        None | Some("dense") => Ok(ActorShape::Dense),
        Some("shared") => {
            let number = |key: &str| {
                get(key)
                    .and_then(|v| v.parse::<usize>().ok())
                    .ok_or_else(|| PolicyError::Shape(format!("a shared actor needs a whole number `{key}`")))
            };
            let window = Window { row: number("row")?, reach: number("reach")?, body: number("body")? };
            let [inputs, .., outputs] = mlp.widths();
            if window.row == 0 || inputs != window.inputs() || outputs != 1 {
                return Err(PolicyError::Shape(format!(
                    "a shared actor over {window:?} takes {} inputs to 1 output; the network takes {inputs} to {outputs}",
                    window.inputs()
                )));
            }
            Ok(ActorShape::Shared(window))
        }
        Some(other) => Err(PolicyError::Shape(format!("unknown actor `{other}` (dense or shared)"))),
    }
}

fn bad(name: &str, problem: String) -> PolicyError {
    PolicyError::Tensor { name: name.into(), problem }
}

/// An f32 tensor's shape and values.
pub(crate) fn read(tensors: &SafeTensors, name: &str) -> Result<(Vec<usize>, Vec<f32>), PolicyError> {
    let t = tensors.tensor(name).map_err(|e| bad(name, e.to_string()))?;
    if t.dtype() != Dtype::F32 {
        return Err(bad(name, format!("{:?}, expected F32", t.dtype())));
    }
    let values = t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    Ok((t.shape().to_vec(), values))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn safetensors_round_trip_and_sac_mean_head() {
        let actor = Mlp::new([5, 6, 4, 6], &mut Rng::new(1));
        let policy = Policy::mean_head(&actor, 3);
        let bytes = policy.to_safetensors().unwrap_or_default();
        let back = Policy::from_safetensors(&bytes).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, policy);
        let x = [0.1, -0.2, 0.3, 0.0, 1.0];
        let full = actor.forward(&x);
        let expected: Vec<f32> = full.iter().take(3).map(|m| m.tanh()).collect();
        assert_eq!(back.act(&x), expected);
        assert!(Policy::from_safetensors(&bytes[..bytes.len() - 4]).is_err());
        assert!(Policy::from_safetensors(b"junk").is_err());
    }

    #[test]
    fn a_shared_actor_keeps_its_window_through_the_file() {
        let window = Window { row: 3, reach: 1, body: 2 };
        let mlp = Mlp::new([window.inputs(), 4, 4, 1], &mut Rng::new(2));
        let mut policy = Policy::with_shape(mlp.clone(), ActorShape::Shared(window));
        policy.tags.insert("residual".into(), "{}".into());
        let back = Policy::from_safetensors(&policy.to_safetensors().unwrap_or_default());
        assert_eq!(back.ok(), Some(policy));
        let wrong = Policy::with_shape(mlp, ActorShape::Shared(Window { reach: 2, ..window }));
        let refused = Policy::from_safetensors(&wrong.to_safetensors().unwrap_or_default());
        assert!(matches!(refused, Err(PolicyError::Shape(_))), "{refused:?}");
    }
}
