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

    /// `y = activation(requant(bias + W x))` for the first `outputs` entries of `y`; `x` holds at
    /// least `inputs` values (checked by the caller).
    pub(crate) fn forward(&self, x: &[i16], y: &mut [i16], activation: Activation) {
        let rows = self.weights.chunks_exact(usize::from(self.inputs));
        for (((out, row), &bias), &scale) in y.iter_mut().zip(rows).zip(&self.bias).zip(&self.scale) {
            let acc = dot(bias, row, x);
            let q = scale.apply(acc);
            *out = match activation {
                Activation::Relu => q.clamp(0, i16::MAX.into()) as i16,
                Activation::Tanh => tanh_q15(q.clamp(i16::MIN.into(), i16::MAX.into()) as i16),
            };
        }
    }
}

/// `acc + sum(w * x)`. Wrapping adds only to keep the loop free of overflow checks: [`BIAS_LIMIT`]
/// and the bounded widths make overflow impossible.
fn dot(acc: i32, w: &[u8], x: &[i16]) -> i32 {
    w.iter().zip(x).fold(acc, |acc, (&w, &x)| acc.wrapping_add(i32::from(w as i8) * i32::from(x)))
}
