//! A trained actor as `snake eval` runs it: the float network (safetensors), or the quantized blob
//! through the firmware's own integer inference, with the observation rounded to Q15 as the brain's
//! would be.

use std::path::Path;

use snake_policy::modular::{self, Context};
use snake_policy::{Layout, MAX_WEIGHTS, Policy, PolicyKey, Scratch};
use snake_rl::ActorShape;

use crate::quantize::quantizer::to_q15;

/// A policy file.
#[derive(Debug)]
pub enum Actor {
    /// `policy.safetensors`.
    Float(snake_rl::Policy),
    /// `policy.blob`.
    Quantized(Vec<u8>),
}

impl Actor {
    /// Reads `path`: a `.blob` is the quantized policy, which must be signed by `key` as the brain
    /// requires; anything else float safetensors.
    pub fn load(path: &Path, key: &PolicyKey) -> Result<Self, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        if path.extension().is_some_and(|e| e == "blob") {
            let blob = snake_policy::signed::open(&bytes, key)
                .map_err(|e| format!("{}: refused as the brain would refuse it: {e:?}", path.display()))?;
            Ok(Actor::Quantized(blob.to_vec()))
        } else {
            snake_rl::Policy::from_safetensors(&bytes)
                .map(Actor::Float)
                .map_err(|e| format!("{}: {e:?}", path.display()))
        }
    }

    /// Calls `f` with the actor as a function from a normalised observation and its context (the
    /// joints flagged and the clock, which the fault-aware actors read) to actions in [-1, 1], checked
    /// against `layout`.
    pub fn with<R>(
        &self,
        layout: Layout,
        f: impl FnOnce(&mut dyn FnMut(&[f32], Context) -> Vec<f32>) -> R,
    ) -> Result<R, String> {
        match self {
            Actor::Float(p) => match p.shape {
                ActorShape::Shared(window) => {
                    // The shared actor runs on any length: padding to the robot's own joints adds
                    // nothing.
                    let rows = layout.action_len();
                    Ok(f(&mut |obs, context| {
                        modular::observe(window, layout, obs, context, rows)
                            .map_or_else(|| vec![0.0; rows], |m| p.act(&m))
                    }))
                }
                ActorShape::Dense => {
                    if (p.observation_len(), p.action_len())
                        != (layout.observation_len(), layout.action_len())
                    {
                        return Err(format!(
                            "the policy takes {} observations and gives {} actions; {} modules need {} and {}",
                            p.observation_len(),
                            p.action_len(),
                            layout.modules(),
                            layout.observation_len(),
                            layout.action_len()
                        ));
                    }
                    Ok(f(&mut |obs, _| p.act(obs)))
                }
            },
            Actor::Quantized(blob) => {
                let mut store = vec![0; MAX_WEIGHTS];
                let policy = Policy::load(blob, layout.modules(), &mut store)
                    .map_err(|e| format!("the blob is refused for {} modules: {e:?}", layout.modules()))?;
                let mut scratch = Scratch::new();
                Ok(f(&mut |obs, context| {
                    let q: Vec<i16> = obs.iter().map(|&x| to_q15(x)).collect();
                    // The layout was checked when the blob loaded, so the length matches.
                    policy.act_in(&q, context, &mut scratch).map_or_else(
                        |_| vec![0.0; layout.action_len()],
                        |a| a.iter().map(|&v| f32::from(v) / 32768.0).collect(),
                    )
                }))
            }
        }
    }
}
