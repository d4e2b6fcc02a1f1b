//! One fully connected layer: int8 weights with a scale per output channel, int16 activations
//! (zero point 0), int32 accumulators, and TFLM requantisation of each output.

use serde::{Deserialize, Serialize};

use crate::blob::BlobError;
use crate::requant::Requant;
use crate::tanh::tanh_q15;

/// Widest hidden layer the firmware's buffers hold.
pub const MAX_HIDDEN: usize = 64;

/// Largest |bias|. With it, `bias + sum(w * x)` over at most 93 inputs stays below
/// 2^30 + 93 * 2^7 * 2^15 < 2^31, so the accumulator cannot overflow.
pub const BIAS_LIMIT: i32 = 1 << 30;

/// What follows a layer's requantisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Activation {
    /// Hidden layers: output clamped to [0, 32767].
    Relu,
    /// Output layer: the Q3.12 pre-activation through [`tanh_q15`], giving an action in Q15.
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
    /// Weights, int8 as two's-complement bytes, row-major: `outputs` rows of `inputs`.
    pub weights: &'a [u8],
    /// Bias of each output channel, in accumulator units.
    pub bias: heapless::Vec<i32, MAX_HIDDEN>,
    /// Requantisation of each output channel: accumulator to output units.
    pub scale: heapless::Vec<Requant, MAX_HIDDEN>,
}

impl Layer<'_> {
    /// Checks the layer's own consistency for `inputs` inputs.
    pub(crate) fn check(&self, inputs: usize) -> Result<(), BlobError> {
        let outputs = usize::from(self.outputs);
        if usize::from(self.inputs) != inputs
            || !(1..=MAX_HIDDEN).contains(&outputs)
            || self.weights.len() != inputs * outputs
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

/// A checked layer as inference runs it: the int8 weights widened to int16 once, at load, so the
/// inner loop multiplies 16-bit pairs (on a Cortex-M4, LLVM turns it into `SMLAD`, two MACs per
/// instruction, as CMSIS-NN's kernels do).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Dense<'w> {
    inputs: usize,
    weights: &'w [i16],
    bias: heapless::Vec<i32, MAX_HIDDEN>,
    scale: heapless::Vec<Requant, MAX_HIDDEN>,
}

impl<'w> Dense<'w> {
    /// `layer` (already checked) with its weights widened into `store`, which has exactly their count.
    pub(crate) fn widen(layer: &Layer<'_>, store: &'w mut [i16]) -> Self {
        for (w, &b) in store.iter_mut().zip(layer.weights) {
            *w = i16::from(b as i8);
        }
        Self {
            inputs: usize::from(layer.inputs),
            weights: store,
            bias: layer.bias.clone(),
            scale: layer.scale.clone(),
        }
    }

    /// Output width.
    pub(crate) fn outputs(&self) -> usize {
        self.bias.len()
    }

    /// Weights, i.e. multiply-accumulates per inference.
    pub(crate) fn macs(&self) -> usize {
        self.weights.len()
    }

    /// `y = activation(requant(bias + W x))` for the first `outputs` entries of `y`; `x` holds at
    /// least `inputs` values (the caller's shapes are checked). The accumulators go through `acc` so
    /// that the multiply-accumulate loop and the requantisation loop each keep their values in
    /// registers.
    pub(crate) fn forward(&self, x: &[i16], acc: &mut [i32], y: &mut [i16], activation: Activation) {
        let Some(x) = x.get(..self.inputs) else { return };
        for ((a, row), &bias) in acc.iter_mut().zip(self.weights.chunks_exact(self.inputs)).zip(&self.bias) {
            *a = dot(bias, row, x);
        }
        for ((out, &a), &scale) in y.iter_mut().zip(acc.iter()).zip(&self.scale) {
            let q = scale.apply(a);
            *out = match activation {
                Activation::Relu => q.clamp(0, i16::MAX.into()) as i16,
                Activation::Tanh => tanh_q15(q.clamp(i16::MIN.into(), i16::MAX.into()) as i16),
            };
        }
    }
}

/// `acc + sum(w * x)` over equal lengths, in pairs (the shape LLVM's ARM parallel-DSP pass turns
/// into `SMLAD`). Wrapping adds only to keep the loop free of overflow checks: [`BIAS_LIMIT`] and
/// the bounded widths make overflow impossible.
fn dot(acc: i32, w: &[i16], x: &[i16]) -> i32 {
    let (w_pairs, w_last) = w.as_chunks::<2>();
    let (x_pairs, x_last) = x.as_chunks::<2>();
    let mac = |acc: i32, w: i16, x: i16| acc.wrapping_add(i32::from(w) * i32::from(x));
    let acc =
        w_pairs.iter().zip(x_pairs).fold(acc, |acc, (&[w0, w1], &[x0, x1])| mac(mac(acc, w0, x0), w1, x1));
    w_last.iter().zip(x_last).fold(acc, |acc, (&w, &x)| mac(acc, w, x))
}
