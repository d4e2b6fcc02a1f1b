//! Training and evaluating the crawling policy: the task options `snake train` and `snake eval` share, and their outputs.

pub mod actor;
pub mod log;
pub mod preset;

use snake_env::{Episode, SnakeEnv};
use snake_policy::modular::Context;

use crate::quantize::actor::{FloatActor, Observations, Seen, with_residual_base};
use crate::quantize::quantizer::{MAX_ACTION_ERROR, quantize_checked};

/// The task: robot, faults, surface, initial states and path; the environment crate's, which the
/// Python binding shares, as clap flags.
pub use snake_env::Task;

/// Runs `act` on `env` for one episode from `seed`, calling `each` after every step; returns the
/// episode and the observations it saw.
pub fn rollout(
    env: &mut SnakeEnv,
    seed: u64,
    act: &mut dyn FnMut(&[f32], Context) -> Vec<f32>,
    mut each: impl FnMut(&SnakeEnv),
) -> Result<(Episode, Vec<Seen>), String> {
    let mut observation = env.reset(seed).map_err(|e| e.to_string())?;
    let mut seen = Vec::new();
    loop {
        let context = env.context();
        let step = env.step(&act(&observation, context));
        seen.push((std::mem::replace(&mut observation, step.observation), context));
        each(env);
        if step.end.is_some() {
            return Ok((env.episode().clone(), seen));
        }
    }
}

/// The observations `actor` sees on `task` in the episodes of `seeds`, each run twice: from rest and
/// from a randomised state, whatever the task's `randomise`. That is what the quantizer calibrates
/// on and is measured on: the actor's own states, the recovery from a disturbed start included
/// (its hidden activations run several times higher there than in a crawl from rest). A residual
/// actor runs on its base.
pub fn rollout_observations(
    actor: &FloatActor,
    task: &Task,
    seeds: std::ops::Range<u64>,
) -> Result<Observations, String> {
    let task = actor::task_for(actor.base, task)?;
    let layout = task.layout()?;
    let mut values = Vec::new();
    for randomise in [0.0, 1.0] {
        let mut env =
            SnakeEnv::new(Task { randomise, ..task.clone() }.config()?).map_err(|e| e.to_string())?;
        for seed in seeds.clone() {
            values
                .extend(rollout(&mut env, seed, &mut |o, context| actor.act(layout, o, context), |_| {})?.1);
        }
    }
    Ok(Observations { layout, values })
}

/// Seeds of the episodes the export calibrates on (from rest and randomised), and as many others it
/// measures the error on.
pub const EXPORT_ROLLOUTS: u64 = 4;

/// Writes the float actor (`policy.safetensors`, a residual actor's base in its metadata) and its
/// quantized blob (`policy.blob`, the base in it too) into `out`:
/// calibrated on the actor's own episodes ([`rollout_observations`] of [`EXPORT_ROLLOUTS`] seeds) on
/// each of `tasks` (a dense actor's one robot, or a modular actor's lengths) and measured on as many
/// others.
/// A blob whose largest action error reaches [`MAX_ACTION_ERROR`] is not written (an error, after
/// the float weights are); the one written is signed by `signer`. Returns the quantizer's report.
pub fn export(
    policy: &snake_rl::Policy,
    tasks: &[Task],
    out: &std::path::Path,
    signer: &crate::keys::Signer,
) -> Result<String, String> {
    let first = tasks.first().ok_or("no task to export for")?;
    let policy = with_residual_base(policy.clone(), first.config()?.residual)?;
    let float = policy.to_safetensors().map_err(|e| e.to_string())?;
    std::fs::write(out.join("policy.safetensors"), &float).map_err(|e| e.to_string())?;
    let actor = FloatActor::from_safetensors(&float, first.layout()?)?;
    let (mut calibration, mut evaluation) = (Vec::new(), Vec::new());
    for task in tasks {
        calibration.push(rollout_observations(&actor, task, 0..EXPORT_ROLLOUTS)?);
        evaluation.push(rollout_observations(&actor, task, EXPORT_ROLLOUTS..2 * EXPORT_ROLLOUTS)?);
    }
    let q = quantize_checked(&actor, &calibration, &evaluation, MAX_ACTION_ERROR)
        .map_err(|e| format!("{}: {e}", out.join("policy.blob").display()))?;
    std::fs::write(out.join("policy.blob"), signer.sign(&q.blob)).map_err(|e| e.to_string())?;
    Ok(format!(
        "quantized: {} bytes; on {} observations of {} other episodes the action error is {:.5} mean, {:.5} max; \
         signed with {}",
        q.blob.len(),
        evaluation.iter().map(|set| set.values.len()).sum::<usize>(),
        2 * EXPORT_ROLLOUTS as usize * tasks.len(),
        q.error.mean,
        q.error.max,
        signer.name
    ))
}
