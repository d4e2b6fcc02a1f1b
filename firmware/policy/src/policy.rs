//! The actor: observation -> hidden (ReLU) -> hidden (ReLU) -> actions (tanh), in integers.

use crate::blob::BlobError;
use crate::layer::{Activation, Layer, MAX_HIDDEN};
use crate::obs::{Layout, MAX_ACTIONS};

/// Layers of the actor: two hidden and the output.
pub const LAYERS: usize = 3;

/// Actions in Q15 (1.0 = 32768), one per yaw joint; scale by the torque limit with
/// [`crate::action::torque`].
pub type Actions = heapless::Vec<i16, MAX_ACTIONS>;

/// The observation does not have 6N-3 values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObservationLength;

/// Activation buffers the caller owns, so the policy itself stays immutable.
#[derive(Clone, Debug)]
pub struct Scratch {
    a: [i16; MAX_HIDDEN],
    b: [i16; MAX_HIDDEN],
}

impl Scratch {
    /// Zeroed buffers.
    pub const fn new() -> Self {
        Self { a: [0; MAX_HIDDEN], b: [0; MAX_HIDDEN] }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

/// A checked quantized actor; its weights borrow the blob they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy<'a> {
    layout: Layout,
    layers: [Layer<'a>; LAYERS],
}

impl<'a> Policy<'a> {
    /// The actor of an N-module snake from its layers, with the checks a loaded blob gets: the
    /// first layer takes 6N-3 inputs, each layer takes the previous one's outputs, the last gives
    /// N-1, and every width, scale and bias is in range.
    pub fn new(modules: u8, layers: [Layer<'a>; LAYERS]) -> Result<Self, BlobError> {
        let layout = Layout::new(modules).map_err(|_| BlobError::ModulesOutOfRange)?;
        let mut inputs = layout.observation_len();
        for layer in &layers {
            layer.check(inputs)?;
            inputs = usize::from(layer.outputs);
        }
        if inputs != layout.action_len() {
            return Err(BlobError::BadShape);
        }
        Ok(Self { layout, layers })
    }

    /// The observation and action sizes.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Layer<'a>; LAYERS] {
        &self.layers
    }

    /// Multiply-accumulates of one inference.
    pub fn macs(&self) -> usize {
        self.layers.iter().map(|l| l.weights.len()).sum()
    }

    /// The actions for a Q15 observation (from [`Layout::observe`]).
    pub fn act(&self, observation: &[i16], scratch: &mut Scratch) -> Result<Actions, ObservationLength> {
        if observation.len() != self.layout.observation_len() {
            return Err(ObservationLength);
        }
        let [hidden1, hidden2, output] = &self.layers;
        let Scratch { a, b } = scratch;
        hidden1.forward(observation, a, Activation::Relu);
        hidden2.forward(a, b, Activation::Relu);
        output.forward(b, a, Activation::Tanh);
        Ok(a.iter().take(self.layout.action_len()).copied().collect())
    }
}
