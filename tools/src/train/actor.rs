//! A trained actor as `snake eval` runs it: the float network (safetensors), or the quantized blob
//! through the firmware's own integer inference, with the observation rounded to Q15 as the brain's
//! would be.

use std::path::Path;

use snake_policy::modular::{self, Context};
use snake_policy::residual::Base;
use snake_policy::{Layout, MAX_WEIGHTS, Policy, PolicyKey, Scratch};
use snake_rl::ActorShape;

use crate::quantize::actor::residual_base;
use crate::quantize::quantizer::to_q15;
use crate::train::Task;

/// A policy file.
#[derive(Debug)]
pub enum Actor {
    /// `policy.safetensors`.
    Float(Box<snake_rl::Policy>),
    /// `policy.blob`.
    Quantized(Vec<u8>),
}

/// The task `task` as an actor residual over `base` (or not) runs it: on its base. Refused for a
/// task that asks for a residual base the actor does not have, or where the environment's base is
/// another.
pub fn task_for(base: Option<Base>, task: &Task) -> Result<Task, String> {
    if task.residual && base.is_none() {
        return Err("--residual: the policy is not a residual actor (its file has no base)".into());
    }
    let task = Task { residual: base.is_some(), ..task.clone() };
    let env_base = task.base();
    if env_base != base {
        return Err(format!("the policy's residual base {base:?} is not the environment's {env_base:?}"));
    }
    Ok(task)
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
                .map(|p| Actor::Float(Box::new(p)))
                .map_err(|e| format!("{}: {e:?}", path.display()))
        }
    }

    /// A residual actor's base, if it is one.
    pub fn base(&self) -> Result<Option<Base>, String> {
        match self {
            Actor::Float(p) => residual_base(p),
            Actor::Quantized(blob) => {
                snake_policy::blob::decode(blob).map(|(_, _, base)| base).map_err(|e| format!("{e:?}"))
            }
        }
    }

    /// The task `task` as this actor runs it ([`task_for`]).
    pub fn task(&self, task: &Task) -> Result<Task, String> {
        task_for(self.base()?, task)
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
