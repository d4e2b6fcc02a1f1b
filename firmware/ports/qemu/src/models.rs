//! Random 64x64 actors for the cost figures: instruction counts do not depend on the weight values,
//! so integers from a xorshift stand in for a trained network, encoded and loaded like any blob.

use snake_policy::blob::{SHARED, encode};
use snake_policy::{LAYERS, Layer, Layout, MAX_ACTIONS, MAX_OBSERVATION, Requant, Shape};

/// Hidden width of the cost figures.
pub const HIDDEN: usize = 64;
/// Room for the largest such blob.
pub const BLOB_CAPACITY: usize = 24 * 1024;

/// Weight bytes (two per weight) for the three layers at their largest.
const WEIGHT_BYTES: usize = 2 * (HIDDEN * MAX_OBSERVATION + HIDDEN * HIDDEN + MAX_ACTIONS * HIDDEN);

struct XorShift(u32);

impl XorShift {
    fn next(&mut self) -> u32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0
    }
}

/// Encodes a random `shape` actor for N modules (a shared one runs on any) with 64x64 hidden layers
/// into `blob`, returning its length.
pub fn random_blob(modules: u8, shape: Shape, blob: &mut [u8]) -> usize {
    let layout = Layout::new(modules).expect("the cost figures use valid module counts");
    let mut rng = XorShift(0x1234_5678 ^ u32::from(modules));
    let mut bytes = [0u8; WEIGHT_BYTES];
    bytes.iter_mut().for_each(|b| *b = rng.next() as u8);
    let (widths, n) = match shape {
        Shape::Dense => ([layout.observation_len(), HIDDEN, HIDDEN, layout.action_len()], modules),
        Shape::Shared(window) => ([window.inputs(), HIDDEN, HIDDEN, 1], SHARED),
    };
    let mut rest: &[u8] = &bytes;
    let layers: [Layer<'_>; LAYERS] = core::array::from_fn(|l| {
        let (inputs, outputs) = (widths[l], widths[l + 1]);
        let (weights, tail) = rest.split_at(2 * inputs * outputs);
        rest = tail;
        Layer {
            inputs: inputs as u16,
            outputs: outputs as u16,
            weights,
            bias: (0..outputs).map(|_| i64::from(rng.next() % 200_001) - 100_000).collect(),
            scale: (0..outputs)
                .map(|_| Requant { multiplier: (1 << 30) | (rng.next() >> 2) as i32, shift: -9 })
                .collect(),
        }
    });
    encode(n, &layers, None, blob).expect("BLOB_CAPACITY holds a 64x64 blob")
}
