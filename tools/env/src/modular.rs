//! The environment through the modular observation (`snake_policy::modular`): a row per joint
//! padded to a fixed row count, so that robots of several lengths share one trainer, its replay
//! buffer and one shared actor. The action has a component per row; those of absent joints are
//! dropped.

use snake_policy::MAX_ACTIONS;
use snake_policy::modular::{Window, observe};

use crate::{EnvError, Episode, SnakeEnv};

/// A [`SnakeEnv`] whose observation is padded to `rows` joint rows of `window`'s width.
pub struct ModularEnv {
    env: SnakeEnv,
    rows: usize,
    window: Window,
}

impl ModularEnv {
    /// `env` padded to `rows` rows, which must hold its joints and be at most [`MAX_ACTIONS`], of
    /// `window`'s (one of [`Window::SHARED`]: [`Window::FAULTS`] adds the joints' fault flags,
    /// [`Window::CLOCK`] the flags and the clock, [`SnakeEnv::context`]).
    pub fn new(env: SnakeEnv, rows: usize, window: Window) -> Result<Self, EnvError> {
        let joints = env.layout().action_len();
        if rows < joints || rows > MAX_ACTIONS {
            return Err(EnvError(format!(
                "{rows} modular rows for {joints} joints: need {joints}..={MAX_ACTIONS}"
            )));
        }
        if !Window::SHARED.contains(&window) {
            return Err(EnvError(format!("{window:?}: the modular observation has {:?}", Window::SHARED)));
        }
        Ok(Self { env, rows, window })
    }

    pub fn env(&self) -> &SnakeEnv {
        &self.env
    }

    fn modular(&self, flat: &[f32]) -> Vec<f32> {
        // The flat observation is the environment's own layout's and `rows` was checked against it.
        observe(self.window, self.env.layout(), flat, self.env.context(), self.rows)
            .map(|m| m.to_vec())
            .unwrap_or_default()
    }
}

impl snake_rl::Env for ModularEnv {
    type Episode = Episode;

    fn observation_len(&self) -> usize {
        self.rows * self.window.row + self.window.body
    }

    fn action_len(&self) -> usize {
        self.rows
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let flat = snake_rl::Env::reset(&mut self.env, seed);
        self.modular(&flat)
    }

    fn step(&mut self, action: &[f32]) -> snake_rl::Step {
        let joints = self.env.layout().action_len();
        let step = snake_rl::Env::step(&mut self.env, &action[..joints.min(action.len())]);
        snake_rl::Step { observation: self.modular(&step.observation), ..step }
    }

    fn episode(&self) -> Episode {
        self.env.episode().clone()
    }
}

#[cfg(test)]
mod tests {
    use snake_rl::Env;

    use snake_policy::modular::{BODY, CLOCK_ROW, FAULT_ROW, ROW};

    use super::*;
    use crate::{RandomFaults, Task};

    #[test]
    fn robots_of_several_lengths_share_one_padded_size() {
        let env = |modules| {
            let task = Task { modules, episode_seconds: 1.0, ..Task::default() };
            ModularEnv::new(SnakeEnv::new(task.config().unwrap()).unwrap(), 10, Window::SNAKE).unwrap()
        };
        let (mut five, mut eleven) = (env(5), env(11));
        assert_eq!(
            (five.observation_len(), five.action_len()),
            (eleven.observation_len(), eleven.action_len())
        );
        let obs = five.reset(3);
        assert_eq!(obs.len(), 10 * ROW + BODY);
        assert!((0..10).all(|r| (obs[r * ROW] == 1.0) == (r < 4)), "presence of 4 joints of 10");
        let step = five.step(&[0.5; 10]);
        assert_eq!(step.observation.len(), obs.len());
        assert!(eleven.reset(3).iter().step_by(ROW).take(10).all(|&p| p == 1.0));
        let task = Task { modules: 13, ..Task::default() };
        assert!(ModularEnv::new(SnakeEnv::new(task.config().unwrap()).unwrap(), 10, Window::SNAKE).is_err());
    }

    #[test]
    fn the_fault_aware_rows_flag_the_episodes_faulty_joints() {
        let task = Task { modules: 9, episode_seconds: 1.0, ..Task::default() };
        let mut config = task.config().unwrap();
        config.random_faults = Some(RandomFaults { max_faults: 3, ..RandomFaults::default() });
        let mut env = ModularEnv::new(SnakeEnv::new(config).unwrap(), 10, Window::FAULTS).unwrap();
        assert_eq!(env.observation_len(), 10 * FAULT_ROW + BODY);
        let mut seen = 0;
        for seed in 0..8 {
            let obs = env.reset(seed);
            let flagged = env.env().context().flagged;
            let flags: Vec<bool> = (0..10).map(|r| obs[r * FAULT_ROW + ROW] == 1.0).collect();
            assert_eq!(flags, (0..10).map(|j| flagged.contains(j)).collect::<Vec<_>>(), "seed {seed}");
            assert_eq!(flagged.0.count_ones() as usize, env.episode().faults.len(), "seed {seed}");
            seen += flagged.0.count_ones();
        }
        assert!(seen > 0, "some draws have faults");
    }

    #[test]
    fn the_clock_ticks_once_a_period_from_where_the_seed_starts_it() {
        let task = Task { modules: 5, episode_seconds: 1.0, ..Task::default() };
        let mut env =
            ModularEnv::new(SnakeEnv::new(task.config().unwrap()).unwrap(), 4, Window::CLOCK).unwrap();
        let obs = env.reset(1234);
        assert_eq!(env.env().context().tick, 34);
        let clock = |obs: &[f32], j: usize| obs[j * CLOCK_ROW + FAULT_ROW..(j + 1) * CLOCK_ROW].to_vec();
        let first = clock(&obs, 0);
        let step = env.step(&[0.0; 4]);
        assert_eq!(env.env().context().tick, 35);
        assert_ne!(clock(&step.observation, 0), first);
        let [s, c] = env.env().context().clock(0);
        assert_eq!(clock(&step.observation, 0), vec![f32::from(s) / 32768.0, f32::from(c) / 32768.0]);
    }
}
