//! The snake robot's policy on the brain's MCU: integer-only inference of the actor network, the
//! blob it arrives in, and the observation it reads.
//!
//! # Arithmetic
//!
//! The actor is `6N-3 -> H1 (ReLU) -> H2 (ReLU) -> N-1 (tanh)`, `H1, H2 <= MAX_HIDDEN`, or, shared
//! by every joint of a robot of any length, `43 -> H1 -> H2 -> 1` over each joint's window of the
//! modular observation ([`modular`]). Weights are
//! int16 with a scale per output channel, activations int16 with zero point 0, accumulators int64,
//! and each output is requantised as TensorFlow Lite Micro does for int16 activations (a mantissa
//! and a shift, [`requant`]). The observation enters in Q15 ([`obs`]); the output layer's pre-activation is
//! Q3.12 and goes through an integer tanh ([`tanh`]) to a Q15 action ([`action`]). No float, no
//! allocation, no panic: every target computes the same bits, checked against golden vectors on x86
//! and on a Cortex-M4 under QEMU (`firmware/ports/qemu`).
//!
//! # Blobs
//!
//! [`Policy::load`] checks a blob ([`blob`]) and unpacks its weights into an aligned int16 store the
//! caller owns (so the inner loop is two MACs per `SMLALD` on the Cortex-M4); [`Policy::act`] runs it
//! with activation buffers the caller owns ([`Scratch`]). The quantizer (`snake quantize`) writes blobs.
#![cfg_attr(not(test), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![warn(missing_docs)]

pub mod action;
pub mod blob;
pub mod kernel;
mod layer;
pub mod modular;
pub mod obs;
mod policy;
pub mod requant;
pub mod residual;
pub mod signed;
pub mod tanh;

#[cfg(test)]
mod tests;

pub use blob::{BlobError, BufferTooSmall};

/// The policy's control rate, Hz: it acts every 20 ms (thesis section 4.7). The environment steps at
/// this rate and the brain runs a policy at it.
pub const CONTROL_HZ: u32 = 50;

/// The Q15 format of observations, hidden activations and actions: 1 sign bit, 15 fractional bits,
/// range [-1, 1).
pub type Q15 = fixed::types::I1F15;
/// The Q3.12 format of the output layer's pre-activation, tanh's input: range [-8, 8).
pub type Q3_12 = fixed::types::I4F12;
pub use kernel::{Kernel, Portable, ROW_ALIGN};
pub use layer::{BIAS_LIMIT, Layer, MAX_HIDDEN};
pub use obs::{Layout, MAX_ACTIONS, MAX_MODULES, MAX_OBSERVATION, MIN_MODULES, Observation, Signal};
pub use policy::{Actions, LAYERS, MAX_WEIGHTS, ObservationLength, Policy, Scratch, Shape};
pub use requant::Requant;
pub use signed::PolicyKey;
