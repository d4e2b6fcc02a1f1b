//! The environment through the modular observation (`snake_policy::modular`): a row per joint
//! padded to a fixed row count, so that robots of several lengths share one trainer, its replay
//! buffer and one shared actor. The action has a component per row; those of absent joints are
//! dropped.

use snake_policy::MAX_ACTIONS;
use snake_policy::modular::{BODY, ROW, observe};

use crate::{EnvError, Episode, SnakeEnv};

/// A [`SnakeEnv`] whose observation is padded to `rows` joint rows.
pub struct ModularEnv {
    env: SnakeEnv,
    rows: usize,
}

impl ModularEnv {
    /// `env` padded to `rows` rows, which must hold its joints and be at most [`MAX_ACTIONS`].
    pub fn new(env: SnakeEnv, rows: usize) -> Result<Self, EnvError> {
        let joints = env.layout().action_len();
        if rows < joints || rows > MAX_ACTIONS {
            return Err(EnvError(format!(
                "{rows} modular rows for {joints} joints: need {joints}..={MAX_ACTIONS}"
            )));
        }
        Ok(Self { env, rows })
    }

    pub fn env(&self) -> &SnakeEnv {
        &self.env
    }

    fn modular(&self, flat: &[f32]) -> Vec<f32> {
        // The flat observation is the environment's own layout's and `rows` was checked against it.
        observe(self.env.layout(), flat, self.rows).map(|m| m.to_vec()).unwrap_or_default()
    }
}

impl snake_rl::Env for ModularEnv {
    type Episode = Episode;

    fn observation_len(&self) -> usize {
        self.rows * ROW + BODY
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

    use super::*;
    use crate::Task;

    #[test]
    fn robots_of_several_lengths_share_one_padded_size() {
        let env = |modules| {
            let task = Task { modules, episode_seconds: 1.0, ..Task::default() };
            ModularEnv::new(SnakeEnv::new(task.config().unwrap()).unwrap(), 10).unwrap()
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
        assert!(ModularEnv::new(SnakeEnv::new(task.config().unwrap()).unwrap(), 10).is_err());
    }
}
