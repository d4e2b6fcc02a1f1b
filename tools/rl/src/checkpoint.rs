//! Checkpoints: one safetensors file holding every network (online and target), every Adam
//! moment, the replay buffer and each environment's actions since its last reset, and in its
//! metadata the config, counters, random-stream and noise states and n-step queues as JSON.
//!
//! The environments themselves are not serialised: a resumed run resets each with the seed its
//! episode began with and replays the actions since, which the environments' determinism brings
//! back to the checkpointed state (checked bit for bit on the observation). So a resumed run is
//! the uninterrupted run, bit for bit (tests/pendulum.rs, and `snake train`'s test on the crawl).
//! The buffer is most of the file: 4 (2 observation + action + 2) bytes per transition held, 450
//! MB for a full million on the snake.

use std::collections::HashMap;
use std::path::Path;

use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use serde::{Deserialize, Serialize};

use crate::Sizes;
use crate::adam::Adam;
use crate::agent::Agent;
use crate::config::Config;
use crate::env::Env;
use crate::mlp::Mlp;
use crate::nstep::NStep;
use crate::policy::{PolicyError, read};
use crate::replay::ReplayBuffer;
use crate::rng::Rng;
use crate::trainer::{SetupError, Slot, Trainer, noise};

const FORMAT: &str = "snake-rl checkpoint 2";

/// Why a checkpoint could not be written or read.
#[derive(Debug)]
pub enum CheckpointError {
    Io(std::io::Error),
    /// Not a safetensors file, or a tensor in it is missing or not f32.
    Tensors(PolicyError),
    /// The metadata is missing, of another format version, or not valid JSON for it.
    Metadata(String),
    /// A tensor's length differs from what the checkpoint's config implies.
    Length {
        name: String,
        expected: usize,
        found: usize,
    },
    /// The environments given do not match the checkpoint.
    Setup(SetupError),
    /// Environment `env`, reset and replayed, did not reach its checkpointed observation: it is
    /// not deterministic, or not the environment the run was checkpointed on.
    Replay {
        env: usize,
    },
}

impl std::fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(e) => write!(f, "checkpoint: {e}"),
            Self::Tensors(e) => write!(f, "checkpoint: {e}"),
            Self::Metadata(e) => write!(f, "checkpoint metadata: {e}"),
            Self::Length { name, expected, found } => {
                write!(f, "checkpoint tensor {name}: {found} values, expected {expected}")
            }
            Self::Setup(e) => write!(f, "checkpoint: {e}"),
            Self::Replay { env } => write!(
                f,
                "checkpoint: environment {env} did not replay to its checkpointed state (not deterministic, \
                 or another task than the checkpointed run's)"
            ),
        }
    }
}

impl std::error::Error for CheckpointError {}

/// The small state, stored as JSON.
#[derive(Serialize, Deserialize)]
struct State {
    sizes: Sizes,
    steps: u64,
    episodes: u64,
    update_credit: u64,
    updates: u64,
    log_alpha: Option<f32>,
    rng: Rng,
    slots: Vec<SlotState>,
    adam_steps: Vec<u64>,
    /// The replay buffer's length and write position.
    replay: (usize, usize),
}

/// An environment's slot, less its actions (a tensor).
#[derive(Serialize, Deserialize)]
struct SlotState {
    rng: Rng,
    noise: Vec<f32>,
    reset_seed: u64,
    episode_return: f32,
    episode_length: u64,
    observation: Vec<f32>,
    nstep: NStep,
}

/// The agent's networks and optimisers, by checkpoint name.
struct Parts<'a> {
    nets: Vec<(&'static str, &'a mut Mlp)>,
    adams: Vec<(&'static str, &'a mut Adam)>,
}

fn parts(agent: &mut Agent) -> Parts<'_> {
    let (critic, mut nets, mut adams) = match agent {
        Agent::Td3(a) => (
            &mut a.critic,
            vec![("actor", &mut a.actor), ("actor_target", &mut a.actor_target)],
            vec![("actor_adam", &mut a.actor_adam)],
        ),
        Agent::Sac(a) => (
            &mut a.critic,
            vec![("actor", &mut a.actor)],
            vec![("actor_adam", &mut a.actor_adam), ("alpha_adam", &mut a.alpha_adam)],
        ),
    };
    let [c1, c2] = &mut critic.nets;
    let [t1, t2] = &mut critic.targets;
    nets.extend([("critic1", c1), ("critic2", c2), ("critic1_target", t1), ("critic2_target", t2)]);
    adams.push(("critic_adam", &mut critic.adam));
    Parts { nets, adams }
}

impl Parts<'_> {
    /// Every f32 array, by tensor name: `actor.l1.weight`, `critic_adam.m3`, ...
    fn arrays(&mut self) -> Vec<(String, &mut Vec<f32>)> {
        let mut out = Vec::new();
        for (name, mlp) in &mut self.nets {
            for (i, p) in mlp.params_mut().enumerate() {
                let what = if i % 2 == 0 { "weight" } else { "bias" };
                out.push((format!("{name}.l{}.{what}", i / 2 + 1), p));
            }
        }
        for (name, adam) in &mut self.adams {
            for (i, m) in adam.first.iter_mut().enumerate() {
                out.push((format!("{name}.m{i}"), m));
            }
            for (i, v) in adam.second.iter_mut().enumerate() {
                out.push((format!("{name}.v{i}"), v));
            }
        }
        out
    }
}

fn format_error(e: safetensors::SafeTensorError) -> CheckpointError {
    CheckpointError::Tensors(PolicyError::Format(e))
}

impl<E: Env> Trainer<E> {
    /// The checkpoint of this run as bytes.
    pub fn checkpoint(&self) -> Result<Vec<u8>, CheckpointError> {
        let mut agent = self.agent.clone();
        let state = State {
            sizes: agent.sizes(),
            steps: self.steps,
            episodes: self.episodes,
            update_credit: self.update_credit,
            updates: agent.updates(),
            log_alpha: match &agent {
                Agent::Sac(a) => Some(a.log_alpha),
                Agent::Td3(_) => None,
            },
            rng: self.rng.clone(),
            slots: self
                .slots
                .iter()
                .map(|s| SlotState {
                    rng: s.rng.clone(),
                    noise: s.noise.state.clone(),
                    reset_seed: s.reset_seed,
                    episode_return: s.episode_return,
                    episode_length: s.episode_length,
                    observation: s.observation.clone(),
                    nstep: s.nstep.clone(),
                })
                .collect(),
            adam_steps: parts(&mut agent).adams.iter().map(|(_, a)| a.steps).collect(),
            replay: self.buffer.cursor(),
        };
        let json =
            |v: Result<String, serde_json::Error>| v.map_err(|e| CheckpointError::Metadata(e.to_string()));
        let metadata = HashMap::from([
            ("format".to_string(), FORMAT.to_string()),
            ("config".to_string(), json(serde_json::to_string(&self.config))?),
            ("state".to_string(), json(serde_json::to_string(&state))?),
        ]);
        let mut parts = parts(&mut agent);
        let mut arrays: Vec<(String, &Vec<f32>)> =
            parts.arrays().into_iter().map(|(n, v)| (n, &*v)).collect();
        arrays.extend(self.buffer.columns().into_iter().map(|(n, v)| (format!("replay.{n}"), v)));
        arrays.extend(self.slots.iter().enumerate().map(|(i, s)| (format!("slot{i}.actions"), &s.actions)));
        let data: Vec<(String, Vec<u8>)> = arrays
            .into_iter()
            .map(|(name, v)| (name, v.iter().flat_map(|x| x.to_le_bytes()).collect()))
            .collect();
        let views = data
            .iter()
            .map(|(n, b)| Ok((n.as_str(), TensorView::new(Dtype::F32, vec![b.len() / 4], b)?)))
            .collect::<Result<Vec<_>, safetensors::SafeTensorError>>()
            .map_err(format_error)?;
        crate::canonical::serialize(views, Some(metadata)).map_err(format_error)
    }

    /// Writes the checkpoint to `path` (through a temporary file, so a crash leaves the old one).
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let bytes = self.checkpoint()?;
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path)).map_err(CheckpointError::Io)
    }

    /// Resumes the run checkpointed in `bytes` on `envs` (as many, of the same sizes, as saved).
    pub fn resume(bytes: &[u8], envs: Vec<E>) -> Result<Self, CheckpointError> {
        let tensors = SafeTensors::deserialize(bytes).map_err(format_error)?;
        let (_, metadata) = SafeTensors::read_metadata(bytes).map_err(format_error)?;
        let meta = metadata.metadata().clone().unwrap_or_default();
        let field = |k: &str| meta.get(k).ok_or_else(|| CheckpointError::Metadata(format!("no {k}")));
        if field("format")? != FORMAT {
            return Err(CheckpointError::Metadata(format!(
                "format {:?}, expected {FORMAT:?}",
                field("format")?
            )));
        }
        let parse_err = |e: serde_json::Error| CheckpointError::Metadata(e.to_string());
        let config: Config = serde_json::from_str(field("config")?).map_err(parse_err)?;
        let state: State = serde_json::from_str(field("state")?).map_err(parse_err)?;
        Trainer::check_envs(&envs, state.sizes, state.slots.len()).map_err(CheckpointError::Setup)?;

        // A fresh agent of the saved shape, then every array overwritten from the file.
        let mut agent = Agent::new(&config, state.sizes, &mut Rng::new(0));
        let mut parts = parts(&mut agent);
        for (name, v) in parts.arrays() {
            let (_, values) = read(&tensors, &name).map_err(CheckpointError::Tensors)?;
            if values.len() != v.len() {
                return Err(CheckpointError::Length { name, expected: v.len(), found: values.len() });
            }
            *v = values;
        }
        if parts.adams.len() != state.adam_steps.len() {
            return Err(CheckpointError::Metadata("optimiser count".into()));
        }
        for ((_, adam), steps) in parts.adams.iter_mut().zip(&state.adam_steps) {
            adam.steps = *steps;
        }
        match &mut agent {
            Agent::Td3(a) => a.updates = state.updates,
            Agent::Sac(a) => {
                a.updates = state.updates;
                a.log_alpha =
                    state.log_alpha.ok_or_else(|| CheckpointError::Metadata("no log_alpha".into()))?;
            }
        }
        let tensor = |name: &str| read(&tensors, name).map(|(_, v)| v).map_err(CheckpointError::Tensors);
        let mut buffer = ReplayBuffer::new(state.sizes.observation, state.sizes.action, config.buffer_size);
        for (name, column) in buffer.columns_mut() {
            *column = tensor(&format!("replay.{name}"))?;
        }
        buffer.restore_cursor(state.replay).map_err(CheckpointError::Metadata)?;
        let mut slots = Vec::with_capacity(state.slots.len());
        for (i, saved) in state.slots.into_iter().enumerate() {
            let mut slot = Slot::new(saved.rng, noise(&config, state.sizes.action));
            if saved.noise.len() != slot.noise.state.len() {
                return Err(CheckpointError::Metadata("noise state length".into()));
            }
            slot.noise.state = saved.noise;
            slot.reset_seed = saved.reset_seed;
            slot.episode_return = saved.episode_return;
            slot.episode_length = saved.episode_length;
            slot.observation = saved.observation;
            slot.nstep = saved.nstep;
            slot.actions = tensor(&format!("slot{i}.actions"))?;
            slots.push(slot);
        }
        let mut envs = envs;
        if let Some(env) = Trainer::replay_envs(&slots, &mut envs, state.sizes.action) {
            return Err(CheckpointError::Replay { env });
        }
        let counters = (state.steps, state.episodes, state.update_credit);
        Ok(Trainer::assemble(config, agent, state.rng, slots, buffer, envs, counters))
    }

    /// Resumes from the checkpoint file at `path`.
    pub fn load(path: &Path, envs: Vec<E>) -> Result<Self, CheckpointError> {
        Self::resume(&std::fs::read(path).map_err(CheckpointError::Io)?, envs)
    }
}
