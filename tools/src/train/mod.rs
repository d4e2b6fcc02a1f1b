//! Training and evaluating the crawling policy: the task options `snake train` and `snake eval` share, and their outputs.

pub mod actor;
pub mod log;
pub mod preset;

use snake_env::{EnvConfig, Episode, SnakeEnv};

use crate::quantize::actor::FloatActor;
use crate::quantize::quantizer::{MAX_ACTION_ERROR, quantize_checked};

/// The task: robot, faults, surface, initial states and path.
#[derive(Debug, Clone, clap::Args)]
pub struct Task {
    /// Modules in the robot.
    #[arg(long, default_value_t = 9, value_parser = clap::value_parser!(u8).range(4..=16))]
    pub modules: u8,
    /// Plant faults: `none`, `thesis` (section 5.1.5: module 3 stuck at 0 ± 0.05 deg, module 5
    /// unpowered, module 7 stuck at 6.8 ± 0.02 deg; needs 8 or more modules), `random` or
    /// `random:K` (each episode draws 0 to K yaw joints, 3 by default, each stuck at an angle within
    /// ±30 deg or unpowered, half and half), or a robot spec TOML whose `faults` are taken.
    #[arg(long, default_value = "none")]
    pub faults: String,
    /// Surface (thesis table 3.3).
    #[arg(long, default_value = "training", value_parser = snake_sim::Surface::names())]
    pub surface: String,
    /// Probability of a randomised initial state (±15 deg, ±60 deg/s on the yaw joints).
    #[arg(long, default_value_t = 0.5)]
    pub randomise: f32,
    /// Commanded path: `straight`, or an arc's radius in metres (`arc:2.5`, `arc:-2.5` turns right).
    #[arg(long, default_value = "straight")]
    pub course: String,
    /// Episode time limit, simulated seconds.
    #[arg(long, default_value_t = 20.0)]
    pub episode_seconds: f32,
    /// Physics step, milliseconds (default 1; `snake train`'s preset may choose another); the
    /// control period (20 ms) must be a whole number of them.
    #[arg(long)]
    pub physics_ms: Option<f32>,
}

impl Task {
    /// The task in the environment crate's words, which the Python binding shares.
    pub fn spec(&self) -> snake_env::Task {
        snake_env::Task {
            modules: self.modules,
            faults: self.faults.clone(),
            surface: self.surface.clone(),
            randomise: self.randomise,
            course: self.course.clone(),
            episode_seconds: self.episode_seconds,
            physics_ms: self.physics_ms,
        }
    }

    /// The environment configuration, validated by building one environment.
    pub fn config(&self) -> Result<EnvConfig, String> {
        self.spec().config().map_err(|e| e.0)
    }

    /// The observation and action sizes of this task's robot.
    pub fn layout(&self) -> Result<snake_policy::Layout, String> {
        snake_policy::Layout::new(self.modules)
            .map_err(|_| format!("--modules {}: out of range", self.modules))
    }

    /// `count` environments of this task.
    pub fn envs(&self, count: usize) -> Result<Vec<SnakeEnv>, String> {
        let config = self.config()?;
        (0..count).map(|_| SnakeEnv::new(config.clone()).map_err(|e| e.to_string())).collect()
    }
}

/// Runs `act` on `env` for one episode from `seed`, calling `each` after every step; returns the
/// episode and the observations it saw.
pub fn rollout(
    env: &mut SnakeEnv,
    seed: u64,
    act: &mut dyn FnMut(&[f32]) -> Vec<f32>,
    mut each: impl FnMut(&SnakeEnv),
) -> Result<(Episode, Vec<Vec<f32>>), String> {
    let mut observation = env.reset(seed).map_err(|e| e.to_string())?;
    let mut seen = Vec::new();
    loop {
        let step = env.step(&act(&observation));
        seen.push(std::mem::replace(&mut observation, step.observation));
        each(env);
        if step.end.is_some() {
            return Ok((env.episode().clone(), seen));
        }
    }
}

/// The observations `actor` sees on `task` in the episodes of `seeds`, each run twice: from rest and
/// from a randomised state, whatever the task's `randomise`. That is what the quantizer calibrates
/// on and is measured on: the actor's own states, the recovery from a disturbed start included
/// (its hidden activations run several times higher there than in a crawl from rest).
pub fn rollout_observations(
    actor: &FloatActor,
    task: &Task,
    seeds: std::ops::Range<u64>,
) -> Result<Vec<Vec<f32>>, String> {
    let mut observations = Vec::new();
    for randomise in [0.0, 1.0] {
        let mut env =
            SnakeEnv::new(Task { randomise, ..task.clone() }.config()?).map_err(|e| e.to_string())?;
        for seed in seeds.clone() {
            observations.extend(rollout(&mut env, seed, &mut |o| actor.act(o), |_| {})?.1);
        }
    }
    Ok(observations)
}

/// Seeds of the episodes the export calibrates on (from rest and randomised), and as many others it
/// measures the error on.
pub const EXPORT_ROLLOUTS: u64 = 4;

/// Writes the float actor (`policy.safetensors`) and its quantized blob (`policy.blob`) into `out`:
/// calibrated on the actor's own episodes ([`rollout_observations`] of [`EXPORT_ROLLOUTS`] seeds) and
/// measured on as many others.
/// A blob whose largest action error reaches [`MAX_ACTION_ERROR`] is not written (an error, after
/// the float weights are); the one written is signed by `signer`. Returns the quantizer's report.
pub fn export(
    policy: &snake_rl::Policy,
    task: &Task,
    out: &std::path::Path,
    signer: &crate::keys::Signer,
) -> Result<String, String> {
    let float = policy.to_safetensors().map_err(|e| e.to_string())?;
    std::fs::write(out.join("policy.safetensors"), &float).map_err(|e| e.to_string())?;
    let actor = FloatActor::from_safetensors(&float, task.layout()?)?;
    let calibration = rollout_observations(&actor, task, 0..EXPORT_ROLLOUTS)?;
    let evaluation = rollout_observations(&actor, task, EXPORT_ROLLOUTS..2 * EXPORT_ROLLOUTS)?;
    let q = quantize_checked(&actor, &calibration, &evaluation, MAX_ACTION_ERROR)
        .map_err(|e| format!("{}: {e}", out.join("policy.blob").display()))?;
    std::fs::write(out.join("policy.blob"), signer.sign(&q.blob)).map_err(|e| e.to_string())?;
    Ok(format!(
        "quantized: {} bytes; on {} observations of {} other episodes the action error is {:.5} mean, {:.5} max; \
         signed with {}",
        q.blob.len(),
        evaluation.len(),
        2 * EXPORT_ROLLOUTS,
        q.error.mean,
        q.error.max,
        signer.name
    ))
}
