//! The quantizer: a float actor (safetensors) -> a policy blob for `snake-policy`, and the report of
//! what quantization cost.

pub mod actor;
#[cfg(test)]
mod golden;
pub mod quantizer;
pub mod rng;

use snake_policy::Layout;
use snake_policy::modular::Context;

use actor::Observations;
use rng::Rng;

/// `count` normalised observations uniform in [-1, 1]^(6N-3), from `seed`, no joint flagged, the clock at 0.
pub fn random_observations(layout: Layout, count: usize, seed: u64) -> Observations {
    let mut rng = Rng::new(seed);
    let values = (0..count)
        .map(|_| ((0..layout.observation_len()).map(|_| rng.symmetric()).collect(), Context::NONE))
        .collect();
    Observations { layout, values }
}
