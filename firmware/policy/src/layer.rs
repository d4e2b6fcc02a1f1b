//! One fully connected layer: int16 weights with a scale per output channel, int16 activations
//! (zero point 0), int64 accumulators, and TFLM requantisation of each output.

use serde::{Deserialize, Serialize};

use crate::Q3_12;
use crate::blob::BlobError;
use crate::kernel::{Kernel, ROW_ALIGN};
use crate::requant::{ACC_LIMIT, Prepared, Requant};
use crate::tanh::tanh;

/// Widest hidden layer the firmware's buffers hold.
pub const MAX_HIDDEN: usize = 64;

/// Largest |bias|. With it, `bias + sum(w * x)` over at most 93 inputs stays below
/// 2^46 + 93 * 2^15 * 2^15 < 2^47, the accumulators the requantisation takes.
pub const BIAS_LIMIT: i64 = 1 << 46;

const _: () = assert!(BIAS_LIMIT + crate::obs::MAX_OBSERVATION as i64 * (1 << 30) < ACC_LIMIT);

/// What follows a layer's requantisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Activation {
    /// Hidden layers: output clamped to [0, 32767].
    Relu,
    /// Output layer: the Q3.12 pre-activation through [`tanh`](crate::tanh::tanh), giving an action in Q15.
    Tanh,
}

/// A layer as the blob holds it. Real values: `x = q_x * s_x`, `w = q_w * s_w[j]`, `y = q_y * s_y`;
/// `scale[j]` is `s_x * s_w[j] / s_y` and `bias[j]` is the real bias over `s_x * s_w[j]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layer<'a> {
    /// Input width.
    pub inputs: u16,
    /// Output width (channels).
    pub outputs: u16,
    /// Weights, int16 little-endian, row-major: `outputs` rows of `inputs`.
    pub weights: &'a [u8],
    /// Bias of each output channel, in accumulator units.
    pub bias: heapless::Vec<i64, MAX_HIDDEN>,
    /// Requantisation of each output channel: accumulator to output units.
    pub scale: heapless::Vec<Requant, MAX_HIDDEN>,
}

impl Layer<'_> {
    /// Checks the layer's own consistency for `inputs` inputs.
    pub(crate) fn check(&self, inputs: usize) -> Result<(), BlobError> {
        let outputs = usize::from(self.outputs);
        if usize::from(self.inputs) != inputs
            || !(1..=MAX_HIDDEN).contains(&outputs)
            || self.weights.len() != 2 * inputs * outputs
            || self.bias.len() != outputs
            || self.scale.len() != outputs
        {
            return Err(BlobError::BadShape);
        }
        if !self.scale.iter().all(|s| s.is_valid()) {
            return Err(BlobError::BadScale);
        }
        if !self.bias.iter().all(|b| (-BIAS_LIMIT..=BIAS_LIMIT).contains(b)) {
            return Err(BlobError::BadBias);
        }
        Ok(())
    }
}

/// Row length of a layer in the weight store: the inputs rounded up to [`ROW_ALIGN`], so that with a
/// 4-byte aligned store every row is too, and kernels take whole blocks (the zero padding adds
/// nothing to the sums, whatever the activations it meets).
pub(crate) const fn stride(inputs: usize) -> usize {
    inputs.next_multiple_of(ROW_ALIGN)
}

/// A checked layer as inference runs it: the weights unpacked once, at load, into aligned int16 rows
/// of [`stride`], so the inner loop multiplies 16-bit pairs (two MACs per `SMLALD` on a Cortex-M4).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Dense<'w> {
    stride: usize,
    weights: &'w [i16],
    bias: heapless::Vec<i64, MAX_HIDDEN>,
    scale: heapless::Vec<Prepared, MAX_HIDDEN>,
}

impl<'w> Dense<'w> {
    /// Store entries `layer` needs.
    pub(crate) fn store_len(layer: &Layer<'_>) -> usize {
        stride(layer.inputs.into()) * usize::from(layer.outputs)
    }

    /// `layer` (already checked) with its weights unpacked into `store`, of [`Dense::store_len`].
    pub(crate) fn unpack(layer: &Layer<'_>, store: &'w mut [i16]) -> Self {
        let inputs = usize::from(layer.inputs);
        let stride = stride(inputs);
        for (row, bytes) in store.chunks_exact_mut(stride).zip(layer.weights.chunks_exact(2 * inputs)) {
            let (values, pad) = row.split_at_mut(inputs);
            for (w, pair) in values.iter_mut().zip(bytes.as_chunks::<2>().0) {
                *w = i16::from_le_bytes(*pair);
            }
            pad.fill(0);
        }
        // Both vectors have the capacity MAX_HIDDEN, so the collect cannot run out of room.
        let scale = layer.scale.iter().map(|&r| Prepared::new(r)).collect();
        Self { stride, weights: store, bias: layer.bias.clone(), scale }
    }

    /// Output width.
    pub(crate) fn outputs(&self) -> usize {
        self.bias.len()
    }

    /// Store entries in use.
    pub(crate) fn store_used(&self) -> usize {
        self.weights.len()
    }

    /// `y = activation(requant(bias + W x))` for the first `outputs` entries of `y`; `x` holds at
    /// least [`stride`] values (the caller's shapes are checked), those past the inputs meet zero
    /// weights. The accumulators go through `acc` so that the multiply-accumulate loop and the
    /// requantisation loop each keep their values in registers.
    pub(crate) fn forward(
        &self,
        kernel: &impl Kernel,
        x: &[i16],
        acc: &mut [i64],
        y: &mut [i16],
        activation: Activation,
    ) {
        let (Some(x), Some(acc)) = (x.get(..self.stride), acc.get_mut(..self.bias.len())) else { return };
        acc.copy_from_slice(&self.bias);
        kernel.accumulate(self.weights, self.stride, x, acc);
        for ((out, &a), &scale) in y.iter_mut().zip(acc.iter()).zip(&self.scale) {
            let q = scale.apply(a);
            *out = match activation {
                Activation::Relu => q.clamp(0, i16::MAX.into()) as i16,
                Activation::Tanh => {
                    tanh(Q3_12::from_bits(q.clamp(i16::MIN.into(), i16::MAX.into()) as i16)).to_bits()
                }
            };
        }
    }
}
