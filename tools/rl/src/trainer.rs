//! The training loop: several environments stepped in parallel, their transitions stored in
//! environment order, updates at the configured ratio, callbacks for progress and logs.
//!
//! Reproducible: every environment owns a random stream (its reset seeds, exploration noise and
//! warm-up actions) and the agent owns another (minibatches and update noise), and transitions
//! enter the replay buffer in environment-index order whatever thread stepped them, so one seed
//! and one environment count give the same run on the same machine.

use crate::agent::Agent;
use crate::config::{Algorithm, Config};
use crate::env::Env;
use crate::noise::Noise;
use crate::policy::Policy;
use crate::replay::ReplayBuffer;
use crate::rng::Rng;
use crate::{Losses, Sizes};

/// What the trainer keeps per environment.
#[derive(Clone, Debug, PartialEq)]
pub struct Slot {
    pub rng: Rng,
    pub noise: Noise,
    pub observation: Vec<f32>,
    pub episode_return: f32,
    pub episode_length: u64,
}

/// An episode that just ended.
#[derive(Debug)]
pub struct EpisodeEnd<S> {
    /// Which environment.
    pub env: usize,
    /// Episodes finished before this one, over all environments.
    pub episode: u64,
    /// The undiscounted sum of rewards.
    pub episode_return: f32,
    pub length: u64,
    /// Transitions so far, over all environments, this episode's last included.
    pub total_steps: u64,
    pub terminated: bool,
    /// The environment's own summary.
    pub summary: S,
}

/// A batch of gradient updates just done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateReport {
    pub total_steps: u64,
    pub updates: u64,
    /// The last update's losses.
    pub losses: Losses,
}

/// Whether training goes on after a callback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    /// Stop after the current step of all environments, leaving a consistent state to checkpoint.
    Stop,
}

/// Progress callbacks; both default to doing nothing, and `()` is the observer that watches nothing.
pub trait Observer<S> {
    fn episode(&mut self, _end: EpisodeEnd<S>) -> Control {
        Control::Continue
    }
    fn update(&mut self, _report: &UpdateReport) -> Control {
        Control::Continue
    }
}

impl<S> Observer<S> for () {}

/// Why [`Trainer::run`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Budget,
    Stopped,
}

/// Why a trainer could not be built for these environments.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SetupError {
    NoEnvironments,
    /// Environment `env` has other observation or action lengths than environment 0 (or the
    /// checkpoint).
    Sizes {
        env: usize,
        expected: Sizes,
        found: Sizes,
    },
    /// A checkpoint's environment count differs from the environments given.
    EnvCount {
        expected: usize,
        found: usize,
    },
}

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoEnvironments => write!(f, "no environments to train on"),
            Self::Sizes { env, expected, found } => {
                write!(f, "environment {env} has sizes {found:?}, expected {expected:?}")
            }
            Self::EnvCount { expected, found } => {
                write!(f, "{found} environments, the checkpoint has {expected}")
            }
        }
    }
}

impl std::error::Error for SetupError {}

/// Training state: agent, replay buffer, streams and counters, and the environments.
pub struct Trainer<E: Env> {
    pub config: Config,
    pub agent: Agent,
    pub rng: Rng,
    pub slots: Vec<Slot>,
    pub buffer: ReplayBuffer,
    /// Transitions so far, over all environments.
    pub steps: u64,
    pub episodes: u64,
    /// Transitions not yet paid for with updates (see `Config::train_freq`).
    pub update_credit: u64,
    envs: Vec<E>,
    threads: usize,
}

impl<E: Env> std::fmt::Debug for Trainer<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("config", &self.config)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

fn sizes_of<E: Env>(envs: &[E]) -> Result<Sizes, SetupError> {
    let size = |e: &E| Sizes { observation: e.observation_len(), action: e.action_len() };
    let expected = envs.first().map(size).ok_or(SetupError::NoEnvironments)?;
    match envs.iter().map(size).enumerate().find(|(_, s)| *s != expected) {
        Some((env, found)) => Err(SetupError::Sizes { env, expected, found }),
        None => Ok(expected),
    }
}

/// The exploration noise of `config`'s algorithm (SAC explores by sampling and has none).
pub(crate) fn noise(config: &Config, action_len: usize) -> Noise {
    let kind = match &config.algorithm {
        Algorithm::Td3(c) => c.exploration,
        Algorithm::Sac(_) => crate::noise::NoiseConfig::Gaussian { sigma: 0.0 },
    };
    Noise::new(kind, action_len)
}

/// One environment's transition, produced on a worker thread.
struct Transition<S> {
    observation: Vec<f32>,
    action: Vec<f32>,
    reward: f32,
    next_observation: Vec<f32>,
    terminated: bool,
    ended: Option<(f32, u64, S)>,
}

impl<E: Env> Trainer<E> {
    /// A fresh run; networks and streams come from `config.seed`.
    pub fn new(config: Config, envs: Vec<E>) -> Result<Self, SetupError> {
        let sizes = sizes_of(&envs)?;
        let mut rng = Rng::stream(config.seed, 0);
        let agent = Agent::new(&config, sizes, &mut rng);
        let slots = (0..envs.len())
            .map(|i| Slot {
                rng: Rng::stream(config.seed, 1 + i as u64),
                noise: noise(&config, sizes.action),
                observation: Vec::new(),
                episode_return: 0.0,
                episode_length: 0,
            })
            .collect();
        Ok(Self::assemble(config, agent, rng, slots, envs, (0, 0, 0)))
    }

    /// The trainer around restored parts; every environment starts a new episode.
    pub(crate) fn assemble(
        config: Config,
        agent: Agent,
        rng: Rng,
        mut slots: Vec<Slot>,
        mut envs: Vec<E>,
        (steps, episodes, update_credit): (u64, u64, u64),
    ) -> Self {
        let sizes = agent.sizes();
        for (slot, env) in slots.iter_mut().zip(&mut envs) {
            slot.observation = env.reset(slot.rng.next_u64());
            slot.noise.reset();
            slot.episode_return = 0.0;
            slot.episode_length = 0;
        }
        let buffer = ReplayBuffer::new(sizes.observation, sizes.action, config.buffer_size);
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(envs.len()).max(1);
        Self { config, agent, rng, slots, buffer, steps, episodes, update_credit, envs, threads }
    }

    pub(crate) fn check_envs(envs: &[E], expected: Sizes, count: usize) -> Result<(), SetupError> {
        let found = sizes_of(envs)?;
        if found != expected {
            return Err(SetupError::Sizes { env: 0, expected, found });
        }
        if envs.len() != count {
            return Err(SetupError::EnvCount { expected: count, found: envs.len() });
        }
        Ok(())
    }

    /// Worker threads stepping the environments (default: the machine's cores).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, self.envs.len().max(1));
    }

    pub fn envs(&self) -> &[E] {
        &self.envs
    }

    /// The deterministic actor as it is now.
    pub fn policy(&self) -> Policy {
        self.agent.policy()
    }

    /// Trains for `steps` more transitions (summed over environments; the last step of all
    /// environments may go past by fewer than their count), or until a callback says stop.
    pub fn run(&mut self, steps: u64, observer: &mut impl Observer<E::Episode>) -> Outcome {
        let end = self.steps.saturating_add(steps);
        while self.steps < end {
            if self.step_all(observer) == Control::Stop {
                return Outcome::Stopped;
            }
        }
        Outcome::Budget
    }

    fn step_all(&mut self, observer: &mut impl Observer<E::Episode>) -> Control {
        let random = self.steps < self.config.learning_starts;
        let agent = &self.agent;
        let work = |(env, slot): (&mut E, &mut Slot)| -> Transition<E::Episode> {
            let action: Vec<f32> = if random {
                (0..agent.sizes().action).map(|_| slot.rng.symmetric()).collect()
            } else {
                agent.explore(&slot.observation, &mut slot.noise, &mut slot.rng)
            };
            let step = env.step(&action);
            slot.episode_return += step.reward;
            slot.episode_length += 1;
            let observation = std::mem::replace(&mut slot.observation, step.observation.clone());
            let ended = (step.terminated || step.truncated).then(|| {
                let end = (slot.episode_return, slot.episode_length, env.episode());
                slot.observation = env.reset(slot.rng.next_u64());
                slot.noise.reset();
                slot.episode_return = 0.0;
                slot.episode_length = 0;
                end
            });
            Transition {
                observation,
                action,
                reward: step.reward,
                next_observation: step.observation,
                terminated: step.terminated,
                ended,
            }
        };
        let pairs: Vec<(&mut E, &mut Slot)> = self.envs.iter_mut().zip(self.slots.iter_mut()).collect();
        let transitions = parallel_map(pairs, self.threads, work);

        let mut control = Control::Continue;
        for (env, t) in transitions.into_iter().enumerate() {
            self.buffer.push(&t.observation, &t.action, t.reward, &t.next_observation, t.terminated);
            self.steps += 1;
            if let Some((episode_return, length, summary)) = t.ended {
                let end = EpisodeEnd {
                    env,
                    episode: self.episodes,
                    episode_return,
                    length,
                    total_steps: self.steps,
                    terminated: t.terminated,
                    summary,
                };
                self.episodes += 1;
                if observer.episode(end) == Control::Stop {
                    control = Control::Stop;
                }
            }
            if self.buffer.len() as u64 >= self.config.learning_starts.max(1) {
                self.update_credit += 1;
            }
        }
        while self.update_credit >= self.config.train_freq.max(1) {
            self.update_credit -= self.config.train_freq.max(1);
            if self.update_batch(observer) == Control::Stop {
                control = Control::Stop;
            }
        }
        control
    }

    fn update_batch(&mut self, observer: &mut impl Observer<E::Episode>) -> Control {
        let mut losses = Losses::default();
        for _ in 0..self.config.gradient_steps {
            let Some(batch) = self.buffer.sample(self.config.batch_size.max(1), &mut self.rng) else {
                return Control::Continue;
            };
            losses = self.agent.update(&batch, &self.config, &mut self.rng);
        }
        observer.update(&UpdateReport { total_steps: self.steps, updates: self.agent.updates(), losses })
    }
}

/// `f` over `items` on up to `threads` threads, results in the items' order.
fn parallel_map<T: Send, R: Send>(items: Vec<T>, threads: usize, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    if threads <= 1 || items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(threads);
    let mut chunks: Vec<Vec<T>> = Vec::new();
    let mut items = items.into_iter().peekable();
    while items.peek().is_some() {
        chunks.push(items.by_ref().take(chunk).collect());
    }
    let f = &f;
    std::thread::scope(|scope| {
        let mut chunks = chunks.into_iter();
        let first = chunks.next().unwrap_or_default();
        let handles: Vec<_> =
            chunks.map(|c| scope.spawn(move || c.into_iter().map(f).collect::<Vec<R>>())).collect();
        let mut out: Vec<R> = first.into_iter().map(f).collect();
        for h in handles {
            // A panicking environment is a bug in it; carry its panic to the caller.
            out.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)));
        }
        out
    })
}
