//! The environment as the trainer sees it: episodes that end in a failure terminate, the time
//! limit truncates.

use crate::{Episode, SnakeEnv};

impl snake_rl::Env for SnakeEnv {
    type Episode = Episode;

    fn observation_len(&self) -> usize {
        self.layout().observation_len()
    }

    fn action_len(&self) -> usize {
        self.layout().action_len()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        // `SnakeEnv::new` built this robot already, so resetting it cannot fail.
        SnakeEnv::reset(self, seed).expect("the environment's robot was validated when it was built")
    }

    fn step(&mut self, action: &[f32]) -> snake_rl::Step {
        let s = SnakeEnv::step(self, action);
        snake_rl::Step {
            observation: s.observation,
            reward: s.reward,
            terminated: s.end.is_some_and(|e| e.is_failure()),
            truncated: s.end.is_some_and(|e| !e.is_failure()),
        }
    }

    fn episode(&self) -> Episode {
        SnakeEnv::episode(self).clone()
    }
}
