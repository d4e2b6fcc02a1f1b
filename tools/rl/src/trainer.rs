//! The training loop: several environments stepped in parallel, their transitions stored in
//! environment order, updates at the configured ratio, callbacks for progress and logs.
//!
//! Each round chooses every environment's action with the current actor, then steps the
//! environments on worker threads while the calling thread does the gradient updates that the
//! transitions already stored have paid for, and then steps environments too. Physics and learning
//! so share the cores without either waiting; the updates of a round see the buffer as it was
//! before that round's transitions.
//!
//! Reproducible: every environment owns a random stream (its reset seeds, exploration noise and
//! warm-up actions) and the agent owns another (minibatches and update noise), and transitions
//! enter the replay buffer in environment-index order whatever thread stepped them, so one seed
//! and one environment count give the same run on the same machine.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use crate::agent::Agent;
use crate::config::{Algorithm, Config, Td3Config};
use crate::env::{Env, Step};
use crate::noise::Noise;
use crate::nstep::NStep;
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
    /// The steps waiting for their n-step return.
    pub nstep: NStep,
    /// The seed the current episode was reset with, and the actions taken since (flat): what a
    /// resumed run replays to bring the environment back to this state.
    pub reset_seed: u64,
    pub actions: Vec<f32>,
}

impl Slot {
    pub(crate) fn new(rng: Rng, noise: Noise) -> Self {
        Self {
            rng,
            noise,
            observation: Vec::new(),
            episode_return: 0.0,
            episode_length: 0,
            nstep: NStep::default(),
            reset_seed: 0,
            actions: Vec::new(),
        }
    }

    /// Resets `env` from this slot's stream and starts the episode's bookkeeping. (The n-step
    /// queue empties itself when the trainer stores the last episode's end.)
    fn start_episode<E: Env>(&mut self, env: &mut E) {
        self.reset_seed = self.rng.next_u64();
        self.actions.clear();
        self.observation = env.reset(self.reset_seed);
        self.noise.reset();
        self.episode_return = 0.0;
        self.episode_length = 0;
    }

    /// Brings `env` back to the state this slot recorded: its reset and the actions since. False
    /// if the observation it reaches differs in any bit from the recorded one.
    pub(crate) fn replay<E: Env>(&self, env: &mut E, action_len: usize) -> bool {
        let mut observation = env.reset(self.reset_seed);
        for action in self.actions.chunks(action_len.max(1)) {
            observation = env.step(action).observation;
        }
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        bits(&observation) == bits(&self.observation)
    }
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
    /// The actor's shape does not fit the environments' sizes.
    Shape(String),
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
            Self::Shape(e) => write!(f, "{e}"),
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

/// One environment's step, produced on a worker thread.
struct Stepped<S> {
    /// The observation the action was chosen on.
    observation: Vec<f32>,
    action: Vec<f32>,
    step: Step,
    /// The return, length and summary of the episode this step ended.
    ended: Option<(f32, u64, S)>,
}

impl<E: Env> Trainer<E> {
    /// A fresh run; networks and streams come from `config.seed`.
    pub fn new(config: Config, mut envs: Vec<E>) -> Result<Self, SetupError> {
        let sizes = sizes_of(&envs)?;
        if let Algorithm::Td3(Td3Config { actor, .. }) = &config.algorithm
            && let Some(misfit) = actor.misfit(sizes)
        {
            return Err(SetupError::Shape(misfit));
        }
        let mut rng = Rng::stream(config.seed, 0);
        let agent = Agent::new(&config, sizes, &mut rng);
        let mut slots: Vec<Slot> = (0..envs.len())
            .map(|i| Slot::new(Rng::stream(config.seed, 1 + i as u64), noise(&config, sizes.action)))
            .collect();
        for (slot, env) in slots.iter_mut().zip(&mut envs) {
            slot.start_episode(env);
        }
        let buffer = ReplayBuffer::new(sizes.observation, sizes.action, config.buffer_size);
        Ok(Self::assemble(config, agent, rng, slots, buffer, envs, (0, 0, 0)))
    }

    /// The trainer around its parts, the environments in the slots' states.
    pub(crate) fn assemble(
        config: Config,
        agent: Agent,
        rng: Rng,
        slots: Vec<Slot>,
        buffer: ReplayBuffer,
        envs: Vec<E>,
        (steps, episodes, update_credit): (u64, u64, u64),
    ) -> Self {
        let threads = cores().min(envs.len()).max(1);
        Self { config, agent, rng, slots, buffer, steps, episodes, update_credit, envs, threads }
    }

    /// Replays every environment to its slot's recorded state, in parallel; the first that does not
    /// reach it, if any.
    pub(crate) fn replay_envs(slots: &[Slot], envs: &mut [E], action_len: usize) -> Option<usize> {
        let items: Vec<_> = envs.iter_mut().zip(slots).collect();
        let (reached, ()) = parallel_map(items, cores(), |(env, slot)| slot.replay(env, action_len), || ());
        reached.iter().position(|ok| !ok)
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
        let actions: Vec<Vec<f32>> = self
            .slots
            .iter_mut()
            .map(|slot| {
                if random {
                    (0..agent.sizes().action).map(|_| slot.rng.symmetric()).collect()
                } else {
                    agent.explore(&slot.observation, &mut slot.noise, &mut slot.rng)
                }
            })
            .collect();
        let freq = self.config.train_freq.max(1);
        let due = self.update_credit / freq;
        self.update_credit -= due * freq;

        let Self { config, agent, rng, slots, buffer, envs, threads, steps, .. } = self;
        let steps = *steps;
        let work = |((env, slot), action): ((&mut E, &mut Slot), Vec<f32>)| {
            let step = env.step(&action);
            slot.actions.extend_from_slice(&action);
            slot.episode_return += step.reward;
            slot.episode_length += 1;
            let observation = std::mem::replace(&mut slot.observation, step.observation.clone());
            let ended = (step.terminated || step.truncated).then(|| {
                let end = (slot.episode_return, slot.episode_length, env.episode());
                slot.start_episode(env);
                end
            });
            Stepped { observation, action, step, ended }
        };
        let items: Vec<_> = envs.iter_mut().zip(slots.iter_mut()).zip(actions).collect();
        let (stepped, mut control) = parallel_map(items, *threads, work, || {
            let mut control = Control::Continue;
            for _ in 0..due {
                if update_batch(agent, buffer, rng, config, steps, observer) == Control::Stop {
                    control = Control::Stop;
                }
            }
            control
        });

        let horizon = (self.config.n_step, self.config.gamma);
        for (env, (s, slot)) in stepped.into_iter().zip(self.slots.iter_mut()).enumerate() {
            let (terminated, next) = (s.step.terminated, &s.step.observation);
            let step = (s.observation, s.action, s.step.reward);
            for r in slot.nstep.push(step, horizon, s.ended.is_some(), terminated) {
                self.buffer.push(&r.observation, &r.action, r.reward, next, r.discount);
            }
            self.steps += 1;
            if let Some((episode_return, length, summary)) = s.ended {
                let end = EpisodeEnd {
                    env,
                    episode: self.episodes,
                    episode_return,
                    length,
                    total_steps: self.steps,
                    terminated,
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
        control
    }
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// `gradient_steps` updates on minibatches from `buffer`, reported to `observer` at `total_steps`.
fn update_batch<S>(
    agent: &mut Agent,
    buffer: &ReplayBuffer,
    rng: &mut Rng,
    config: &Config,
    total_steps: u64,
    observer: &mut impl Observer<S>,
) -> Control {
    let mut losses = Losses::default();
    for _ in 0..config.gradient_steps {
        let Some(batch) = buffer.sample(config.batch_size.max(1), rng) else {
            return Control::Continue;
        };
        losses = agent.update(&batch, config, rng);
    }
    observer.update(&UpdateReport { total_steps, updates: agent.updates(), losses })
}

/// `f` over `items` on `threads` threads, results in the items' order: this thread runs
/// `meanwhile` while `threads - 1` workers take items one at a time, then it takes items too. So
/// neither the updates nor the environments wait, and no more threads run than there are cores.
fn parallel_map<T: Send, R: Send, M>(
    items: Vec<T>,
    threads: usize,
    f: impl Fn(T) -> R + Sync,
    meanwhile: impl FnOnce() -> M,
) -> (Vec<R>, M) {
    let count = items.len();
    let items: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let results: Vec<Mutex<Option<R>>> = (0..count).map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let take = || {
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let (Some(item), Some(result)) = (items.get(i), results.get(i)) else { break };
            // Each index is taken once, so neither lock is ever contended or poisoned by another.
            let t = item.lock().unwrap_or_else(PoisonError::into_inner).take();
            if let Some(t) = t {
                *result.lock().unwrap_or_else(PoisonError::into_inner) = Some(f(t));
            }
        }
    };
    let m = std::thread::scope(|scope| {
        let workers: Vec<_> = (1..threads.min(count)).map(|_| scope.spawn(take)).collect();
        let m = meanwhile();
        take();
        for w in workers {
            // A panicking environment is a bug in it; carry its panic to the caller.
            w.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
        }
        m
    });
    let out =
        results.into_iter().filter_map(|r| r.into_inner().unwrap_or_else(PoisonError::into_inner)).collect();
    (out, m)
}
