//! The actor: observation -> hidden (ReLU) -> hidden (ReLU) -> actions (tanh), in integers.

use crate::blob::BlobError;
use crate::kernel::{Kernel, Portable};
use crate::layer::{Activation, Dense, Layer, MAX_HIDDEN, stride};
use crate::obs::{Layout, MAX_ACTIONS, MAX_OBSERVATION};

/// Layers of the actor: two hidden and the output.
pub const LAYERS: usize = 3;

/// Weight-store entries that every policy fits in (22.5 KiB): rows padded to `ROW_ALIGN`.
pub const MAX_WEIGHTS: usize =
    MAX_HIDDEN * stride(MAX_OBSERVATION) + MAX_HIDDEN * MAX_HIDDEN + MAX_ACTIONS * MAX_HIDDEN;

/// Actions in Q15 (1.0 = 32768), one per yaw joint; scale by the torque limit with
/// [`crate::action::torque`].
pub type Actions = heapless::Vec<i16, MAX_ACTIONS>;

/// The observation does not have 6N-3 values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObservationLength;

/// Activation buffers the caller owns, so the policy itself stays immutable. Every field's size is a
/// multiple of 8 bytes and the i64 field aligns the struct, so each buffer starts 8-byte aligned.
#[derive(Clone, Debug)]
pub struct Scratch {
    acc: [i64; MAX_HIDDEN],
    input: [i16; stride(MAX_OBSERVATION)],
    a: [i16; MAX_HIDDEN],
    b: [i16; MAX_HIDDEN],
}

impl Scratch {
    /// Zeroed buffers.
    pub const fn new() -> Self {
        Self {
            acc: [0; MAX_HIDDEN],
            input: [0; stride(MAX_OBSERVATION)],
            a: [0; MAX_HIDDEN],
            b: [0; MAX_HIDDEN],
        }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

/// A checked quantized actor. Its weights live, unpacked into aligned rows, in a store the caller
/// owns (the blob itself can be dropped once loaded).
#[derive(Clone, Debug, PartialEq)]
pub struct Policy<'w> {
    layout: Layout,
    layers: [Dense<'w>; LAYERS],
}

impl<'w> Policy<'w> {
    /// The actor of an N-module snake from its layers, with the checks a loaded blob gets: the
    /// first layer takes 6N-3 inputs, each layer takes the previous one's outputs, the last gives
    /// N-1, and every width, scale and bias is in range. The weights are unpacked into `store`,
    /// which needs one entry per weight plus the padding of each row to a multiple of `ROW_ALIGN` values
    /// ([`MAX_WEIGHTS`] always do); inference runs fastest with a 4-byte aligned store.
    pub fn new(modules: u8, layers: &[Layer<'_>; LAYERS], store: &'w mut [i16]) -> Result<Self, BlobError> {
        let layout = Layout::new(modules).map_err(|_| BlobError::ModulesOutOfRange)?;
        let mut inputs = layout.observation_len();
        for layer in layers {
            layer.check(inputs)?;
            inputs = usize::from(layer.outputs);
        }
        if inputs != layout.action_len() {
            return Err(BlobError::BadShape);
        }
        let [l1, l2, l3] = layers;
        let (s1, rest) = store.split_at_mut_checked(Dense::store_len(l1)).ok_or(BlobError::NoRoom)?;
        let (s2, rest) = rest.split_at_mut_checked(Dense::store_len(l2)).ok_or(BlobError::NoRoom)?;
        let (s3, _) = rest.split_at_mut_checked(Dense::store_len(l3)).ok_or(BlobError::NoRoom)?;
        let layers = [Dense::unpack(l1, s1), Dense::unpack(l2, s2), Dense::unpack(l3, s3)];
        Ok(Self { layout, layers })
    }

    /// The observation and action sizes.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Multiply-accumulates of one inference: the weights of the network.
    pub fn macs(&self) -> usize {
        let mut inputs = self.layout.observation_len();
        self.layers.iter().map(|l| core::mem::replace(&mut inputs, l.outputs()) * l.outputs()).sum()
    }

    /// Weight-store entries in use.
    pub fn store_len(&self) -> usize {
        self.layers.iter().map(Dense::store_used).sum()
    }

    /// The actions for a Q15 observation (from [`Layout::observe`]), with the portable kernel.
    pub fn act(&self, observation: &[i16], scratch: &mut Scratch) -> Result<Actions, ObservationLength> {
        self.act_with(&Portable, observation, scratch)
    }

    /// [`Policy::act`] with a port's own multiply-accumulate kernel.
    pub fn act_with(
        &self,
        kernel: &impl Kernel,
        observation: &[i16],
        scratch: &mut Scratch,
    ) -> Result<Actions, ObservationLength> {
        if observation.len() != self.layout.observation_len() {
            return Err(ObservationLength);
        }
        let [hidden1, hidden2, output] = &self.layers;
        let Scratch { acc, input, a, b } = scratch;
        // Copied so that the first layer, like the others, reads an aligned buffer of whole blocks.
        input.iter_mut().zip(observation).for_each(|(i, &o)| *i = o);
        hidden1.forward(kernel, input, acc, a, Activation::Relu);
        hidden2.forward(kernel, a, acc, b, Activation::Relu);
        output.forward(kernel, b, acc, a, Activation::Tanh);
        Ok(a.iter().take(output.outputs()).copied().collect())
    }
}
