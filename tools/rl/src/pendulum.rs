//! Gymnasium's Pendulum-v1, written out, to validate the algorithms on a task with published
//! results (TD3 and SAC reach about -150 to -200 within 20,000 steps).

use crate::env::{Env, Step};
use crate::rng::Rng;

const MAX_SPEED: f32 = 8.0;
const MAX_TORQUE: f32 = 2.0;
const DT: f32 = 0.05;
const G: f32 = 10.0;
const M: f32 = 1.0;
const L: f32 = 1.0;
/// Gymnasium's `TimeLimit` for Pendulum-v1.
pub const EPISODE_STEPS: u32 = 200;

/// The swing-up task: observation [cos θ, sin θ, θ̇], action a torque in [-1, 1] x 2 N m.
#[derive(Clone, Debug, Default)]
pub struct Pendulum {
    theta: f32,
    speed: f32,
    steps: u32,
}

/// The env's episode summary: where the pendulum ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendulumEpisode {
    /// |θ| at the end, 0 upright.
    pub final_angle: f32,
}

fn wrap(x: f32) -> f32 {
    (x + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

impl Pendulum {
    fn observation(&self) -> Vec<f32> {
        vec![self.theta.cos(), self.theta.sin(), self.speed]
    }
}

impl Env for Pendulum {
    type Episode = PendulumEpisode;

    fn observation_len(&self) -> usize {
        3
    }

    fn action_len(&self) -> usize {
        1
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let mut rng = Rng::new(seed);
        self.theta = std::f32::consts::PI * rng.symmetric();
        self.speed = rng.symmetric();
        self.steps = 0;
        self.observation()
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let u = MAX_TORQUE * action.first().copied().unwrap_or(0.0).clamp(-1.0, 1.0);
        let th = wrap(self.theta);
        let reward = -(th * th + 0.1 * self.speed * self.speed + 0.001 * u * u);
        self.speed = (self.speed + (3.0 * G / (2.0 * L) * self.theta.sin() + 3.0 / (M * L * L) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.theta += self.speed * DT;
        self.steps += 1;
        Step {
            observation: self.observation(),
            reward,
            terminated: false,
            truncated: self.steps >= EPISODE_STEPS,
        }
    }

    fn episode(&self) -> PendulumEpisode {
        PendulumEpisode { final_angle: wrap(self.theta).abs() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_still_costs_pi_squared_per_step() {
        let mut p = Pendulum { theta: std::f32::consts::PI, speed: 0.0, steps: 0 };
        let s = p.step(&[0.0]);
        assert!((s.reward + std::f32::consts::PI.powi(2)).abs() < 1e-4);
        assert!((2..EPISODE_STEPS).all(|_| !p.step(&[0.0]).truncated));
        assert!(p.step(&[0.0]).truncated);
    }
}
