//! n-step returns (Sutton and Barto, section 7.1; as Rainbow and FastTD3 use them): a transition
//! enters the replay buffer as `(s_t, a_t, Σ_{i<k} γ^i r_{t+i}, s_{t+k}, γ^k)` once `k = n` steps
//! have followed it, or with a shorter `k` when the episode ends first (discount 0 on a true
//! terminal; a time limit still bootstraps). With `n = 1` it is the plain one-step transition.
//! The return is off-policy biased by the `n - 1` later actions, which the larger targets' lower
//! variance and faster propagation of reward pay for at low update-to-data ratios.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// The steps an environment took that are not yet in the buffer.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NStep {
    pending: VecDeque<(Vec<f32>, Vec<f32>, f32)>,
}

/// A transition ready for the replay buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct Ready {
    pub observation: Vec<f32>,
    pub action: Vec<f32>,
    pub reward: f32,
    pub discount: f32,
}

impl NStep {
    /// Adds the step `(observation, action, reward)` that led to the next observation; returns
    /// the transitions now complete, oldest first. They all end at that next observation.
    /// `ended` empties the queue, `terminated` says the episode's value ends there too.
    pub fn push(
        &mut self,
        step: (Vec<f32>, Vec<f32>, f32),
        (n, gamma): (usize, f32),
        ended: bool,
        terminated: bool,
    ) -> Vec<Ready> {
        self.pending.push_back(step);
        let mut out = Vec::new();
        while ended && !self.pending.is_empty() || self.pending.len() >= n.max(1) {
            let (reward, k) =
                self.pending.iter().fold((0.0, 0), |(sum, k), (_, _, r)| (sum + gamma.powi(k) * r, k + 1));
            let Some((observation, action, _)) = self.pending.pop_front() else { break };
            let discount = if terminated { 0.0 } else { gamma.powi(k) };
            out.push(Ready { observation, action, reward, discount });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(i: u8) -> (Vec<f32>, Vec<f32>, f32) {
        (vec![f32::from(i)], vec![0.0], f32::from(i + 1))
    }

    #[test]
    fn one_step_is_the_plain_transition() {
        let mut q = NStep::default();
        let out = q.push(step(0), (1, 0.9), false, false);
        assert_eq!(out, [Ready { observation: vec![0.0], action: vec![0.0], reward: 1.0, discount: 0.9 }]);
        let out = q.push(step(1), (1, 0.9), true, true);
        assert_eq!(out[0].discount, 0.0);
    }

    #[test]
    fn three_step_returns_and_the_episode_end() {
        let (n, g) = (3, 0.5);
        let mut q = NStep::default();
        assert!(q.push(step(0), (n, g), false, false).is_empty());
        assert!(q.push(step(1), (n, g), false, false).is_empty());
        let out = q.push(step(2), (n, g), false, false);
        // 1 + 0.5 * 2 + 0.25 * 3, bootstrapped at 0.5^3.
        assert_eq!((out.len(), out[0].reward, out[0].discount), (1, 2.75, 0.125));
        // A time limit after step 3: the three pending steps flush with 3, 2 and 1 step returns.
        let out = q.push(step(3), (n, g), true, false);
        let got: Vec<(f32, f32, f32)> =
            out.iter().map(|r| (r.observation[0], r.reward, r.discount)).collect();
        assert_eq!(got, [(1.0, 2.0 + 1.5 + 1.0, 0.125), (2.0, 3.0 + 2.0, 0.25), (3.0, 4.0, 0.5)]);
        // A terminal: no bootstrap.
        q.push(step(0), (n, g), false, false);
        let out = q.push(step(1), (n, g), true, true);
        assert_eq!(out.iter().map(|r| r.discount).collect::<Vec<_>>(), [0.0, 0.0]);
        assert_eq!(out[0].reward, 1.0 + 0.5 * 2.0);
    }
}
