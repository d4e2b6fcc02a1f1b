//! Many environments of one task stepped together, on the machine's cores, into buffers the caller
//! owns: what a vector environment of Gymnasium (the Python binding) or any batched learner steps.
//!
//! Resets follow Gymnasium's next-step autoreset: the step that ends an episode returns its last
//! observation and its end; the next step of that environment ignores its action and returns the
//! new episode's first observation, with a reward of 0 and neither flag set.
//!
//! Seeds: [`VecEnv::reset`] with a seed `s` starts environment `i` from `s + i`, as Gymnasium's vector
//! environments seed theirs. Every later episode of an environment is seeded with [`next_seed`] of
//! its previous seed, so a run is determined by its first seed and its actions, whatever the thread
//! count.

use crate::{End, EnvConfig, EnvError, Episode, SnakeEnv, Terms};

/// The seed of the episode after one seeded `seed`: SplitMix64's output function, so consecutive
/// episodes' seeds are far apart.
pub fn next_seed(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What one environment's step left besides its observation, reward and flags.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// The reward's terms (all 0 on a reset step).
    pub terms: Terms,
    /// Why the episode ended at this step, if it did.
    pub end: Option<End>,
    /// This step was the reset of an autoreset: its action was not applied.
    pub reset: bool,
    /// Action components outside [-1, 1] that were clamped to it at this step.
    pub clipped: u32,
    /// The summary of the episode that ended at this step.
    pub episode: Option<Episode>,
}

/// The buffers one [`VecEnv::step`] fills, each with one row per environment.
#[derive(Debug)]
pub struct StepOut<'a> {
    /// `num_envs × observation_len`, row-major.
    pub observations: &'a mut [f32],
    pub rewards: &'a mut [f64],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    pub infos: &'a mut [StepInfo],
}

/// Buffers of one step that own their memory, for callers in Rust.
#[derive(Debug, Clone, Default)]
pub struct Buffers {
    pub observations: Vec<f32>,
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub infos: Vec<StepInfo>,
}

impl Buffers {
    /// Buffers sized for `env`.
    pub fn new(env: &VecEnv) -> Self {
        let n = env.num_envs();
        Self {
            observations: vec![0.0; n * env.observation_len()],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            infos: vec![StepInfo::default(); n],
        }
    }

    /// The buffers as one step's output.
    pub fn out(&mut self) -> StepOut<'_> {
        StepOut {
            observations: &mut self.observations,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            infos: &mut self.infos,
        }
    }
}

/// Environments of one configuration, stepped on worker threads.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<SnakeEnv>,
    layout: snake_policy::Layout,
    /// Each environment's current episode's seed.
    seeds: Vec<u64>,
    /// Which environments ended at the last step, and so reset at the next.
    ended: Vec<bool>,
    threads: usize,
}

/// One environment's outcome of a step, made on a worker thread.
struct Outcome {
    observation: Vec<f32>,
    reward: f64,
    info: StepInfo,
}

impl VecEnv {
    /// `num_envs` environments of `config` on the machine's cores, each reset from seed `i`.
    pub fn new(config: &EnvConfig, num_envs: usize) -> Result<Self, EnvError> {
        let envs = (0..num_envs).map(|_| SnakeEnv::new(config.clone())).collect::<Result<Vec<_>, _>>()?;
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let layout = envs
            .first()
            .map(SnakeEnv::layout)
            .ok_or_else(|| EnvError("a vector environment needs at least one environment".into()))?;
        let mut v = Self { envs, layout, seeds: vec![0; num_envs], ended: vec![false; num_envs], threads: 1 };
        v.set_threads(threads);
        Ok(v)
    }

    /// Worker threads (at least 1, at most one per environment).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads.clamp(1, self.envs.len());
    }

    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    pub fn observation_len(&self) -> usize {
        self.layout.observation_len()
    }

    pub fn action_len(&self) -> usize {
        self.layout.action_len()
    }

    /// Each environment's current episode's seed.
    pub fn seeds(&self) -> &[u64] {
        &self.seeds
    }

    /// Resets every environment, from `seed + i` or, without a seed, from each one's next seed;
    /// writes the first observations into `observations` (`num_envs × observation_len`).
    pub fn reset(&mut self, seed: Option<u64>, observations: &mut [f32]) -> Result<(), EnvError> {
        self.check_len("observations", observations.len(), self.observation_len())?;
        for (i, s) in self.seeds.iter_mut().enumerate() {
            *s = seed.map_or_else(|| next_seed(*s), |seed| seed.wrapping_add(i as u64));
        }
        let seeds = self.seeds.clone();
        let outcomes = self.parallel(
            |env, i, _| {
                env.reset(seeds[i]).map(|observation| Outcome {
                    observation,
                    reward: 0.0,
                    info: StepInfo::default(),
                })
            },
            &[],
        )?;
        for (row, o) in observations.chunks_exact_mut(self.observation_len()).zip(&outcomes) {
            row.copy_from_slice(&o.observation);
        }
        self.ended.fill(false);
        Ok(())
    }

    /// One control period of every environment: `actions` is `num_envs × action_len`, row-major, each
    /// in [-1, 1] (values beyond are clamped to it, and counted in [`StepInfo::clipped`]). A
    /// non-finite action is refused before any environment steps.
    pub fn step(&mut self, actions: &[f32], out: StepOut<'_>) -> Result<(), EnvError> {
        let (obs_len, act_len) = (self.observation_len(), self.action_len());
        self.check_len("actions", actions.len(), act_len)?;
        self.check_len("observations", out.observations.len(), obs_len)?;
        for (name, len) in [
            ("rewards", out.rewards.len()),
            ("terminated", out.terminated.len()),
            ("truncated", out.truncated.len()),
            ("infos", out.infos.len()),
        ] {
            self.check_len(name, len, 1)?;
        }
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(EnvError(format!(
                "action {} of environment {} is {}: actions must be finite",
                i % act_len,
                i / act_len,
                actions[i]
            )));
        }
        let ended = self.ended.clone();
        let seeds: Vec<u64> =
            self.seeds.iter().zip(&ended).map(|(&s, &e)| if e { next_seed(s) } else { s }).collect();
        let outcomes = self.parallel(
            |env, i, action| {
                if ended[i] {
                    let observation = env.reset(seeds[i])?;
                    return Ok(Outcome {
                        observation,
                        reward: 0.0,
                        info: StepInfo { reset: true, ..StepInfo::default() },
                    });
                }
                let clipped = action.iter().filter(|a| a.abs() > 1.0).count() as u32;
                let s = env.step(action);
                let episode = s.end.map(|_| env.episode().clone());
                let info = StepInfo { terms: s.terms, end: s.end, reset: false, clipped, episode };
                Ok(Outcome { observation: s.observation, reward: f64::from(s.reward), info })
            },
            actions,
        )?;
        self.seeds = seeds;
        for (i, o) in outcomes.into_iter().enumerate() {
            if let Some(row) = out.observations.get_mut(i * obs_len..(i + 1) * obs_len) {
                row.copy_from_slice(&o.observation);
            }
            out.rewards[i] = o.reward;
            out.terminated[i] = o.info.end.is_some_and(End::is_failure);
            out.truncated[i] = o.info.end.is_some_and(|e| !e.is_failure());
            self.ended[i] = o.info.end.is_some();
            out.infos[i] = o.info;
        }
        Ok(())
    }

    fn check_len(&self, name: &str, len: usize, per_env: usize) -> Result<(), EnvError> {
        let want = self.envs.len() * per_env;
        if len == want {
            Ok(())
        } else {
            Err(EnvError(format!(
                "{name}: {len} values for {} environments of {per_env} each ({want})",
                self.envs.len()
            )))
        }
    }

    /// `f(env, index, its action row)` on every environment, in contiguous chunks, one per thread;
    /// the outcomes in the environments' order.
    fn parallel(
        &mut self,
        f: impl Fn(&mut SnakeEnv, usize, &[f32]) -> Result<Outcome, EnvError> + Sync,
        actions: &[f32],
    ) -> Result<Vec<Outcome>, EnvError> {
        let act_len = self.action_len();
        let per_thread = self.envs.len().div_ceil(self.threads);
        let run = |(c, envs): (usize, &mut [SnakeEnv])| -> Result<Vec<Outcome>, EnvError> {
            (envs.iter_mut().enumerate())
                .map(|(k, env)| {
                    let i = c * per_thread + k;
                    f(env, i, actions.get(i * act_len..(i + 1) * act_len).unwrap_or(&[]))
                })
                .collect()
        };
        let mut chunks = self.envs.chunks_mut(per_thread).enumerate();
        let first = chunks.next();
        let results: Vec<Result<Vec<Outcome>, EnvError>> = std::thread::scope(|scope| {
            let workers: Vec<_> = chunks.map(|chunk| scope.spawn(|| run(chunk))).collect();
            let mine = first.map(run).unwrap_or_else(|| Ok(Vec::new()));
            std::iter::once(mine)
                .chain(workers.into_iter().map(|w| w.join().unwrap_or_else(|p| std::panic::resume_unwind(p))))
                .collect()
        });
        results.into_iter().try_fold(Vec::with_capacity(self.envs.len()), |mut all, r| {
            all.extend(r?);
            Ok(all)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Task;

    fn config() -> EnvConfig {
        Task { modules: 5, randomise: 1.0, episode_seconds: 0.1, ..Task::default() }.config().unwrap()
    }

    /// Steps `threads` workers' vector for `steps` steps; returns every observation row it wrote.
    fn run(threads: usize, steps: usize) -> (Vec<f32>, Vec<StepInfo>) {
        let mut v = VecEnv::new(&config(), 3).unwrap();
        v.set_threads(threads);
        let mut b = Buffers::new(&v);
        v.reset(Some(9), &mut b.observations).unwrap();
        let mut seen = b.observations.clone();
        let mut infos_seen = Vec::new();
        for k in 0..steps {
            let actions: Vec<f32> =
                (0..v.num_envs() * v.action_len()).map(|i| ((k + i) as f32 * 0.7).sin()).collect();
            v.step(&actions, b.out()).unwrap();
            seen.extend_from_slice(&b.observations);
            infos_seen.extend(b.infos.iter().cloned());
        }
        (seen, infos_seen)
    }

    #[test]
    fn the_thread_count_changes_nothing() {
        assert_eq!(run(1, 12), run(3, 12));
    }

    #[test]
    fn each_environment_is_a_plain_environment_from_its_seed_through_the_autoreset() {
        let (seen, infos) = run(2, 12);
        let (n, obs_len) = (3, 27);
        let row = |step: usize, env: usize| &seen[(step * n + env) * obs_len..(step * n + env + 1) * obs_len];
        let mut plain = SnakeEnv::new(config()).unwrap();
        for env in 0..n {
            assert_eq!(plain.reset(9 + env as u64).unwrap(), row(0, env));
            for k in 0..5 {
                let actions: Vec<f32> = (0..4).map(|j| ((k + env * 4 + j) as f32 * 0.7).sin()).collect();
                assert_eq!(plain.step(&actions).observation, row(k + 1, env));
            }
            // 0.1 s is five steps: the fifth ends the episode, the sixth resets from the next seed.
            assert_eq!(infos[4 * n + env].end, Some(End::TimeLimit));
            assert!(infos[5 * n + env].reset);
            assert_eq!(plain.reset(next_seed(9 + env as u64)).unwrap(), row(6, env));
        }
    }

    #[test]
    fn wrong_lengths_and_non_finite_actions_are_refused() {
        let mut v = VecEnv::new(&config(), 2).unwrap();
        let mut b = Buffers::new(&v);
        assert!(v.reset(None, &mut b.observations[1..]).unwrap_err().0.contains("observations: 53 values"));
        let mut step = |actions: &[f32]| v.step(actions, b.out()).map_err(|e| e.0);
        assert!(step(&[0.0; 7]).unwrap_err().contains("actions: 7 values for 2 environments of 4 each (8)"));
        let mut nan = [0.0; 8];
        nan[6] = f32::NAN;
        assert!(step(&nan).unwrap_err().contains("action 2 of environment 1 is NaN"));
        assert!(VecEnv::new(&config(), 0).is_err());
    }
}
