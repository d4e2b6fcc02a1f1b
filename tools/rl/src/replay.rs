//! The replay buffer: a ring of transitions in flat arrays, sampled uniformly with replacement
//! (as Stable-Baselines3 does).

use crate::rng::Rng;

/// Transitions `(s, a, r, s', d)`, with `d` the discount on the bootstrapped value `Q(s')`: `γ` for
/// a one-step transition, `γ^k` for a `k`-step return, 0 where the episode terminated. The oldest
/// is overwritten once `capacity` is reached.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayBuffer {
    observation_len: usize,
    action_len: usize,
    capacity: usize,
    len: usize,
    next: usize,
    observations: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_observations: Vec<f32>,
    discounts: Vec<f32>,
}

/// A sampled minibatch, row-major `[batch][len]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Batch {
    pub size: usize,
    pub observations: Vec<f32>,
    pub actions: Vec<f32>,
    pub rewards: Vec<f32>,
    pub next_observations: Vec<f32>,
    /// The factor on `Q(s')` in the target `r + d Q(s')`.
    pub discounts: Vec<f32>,
}

impl ReplayBuffer {
    /// Memory grows with use up to `capacity` transitions, so a large capacity costs nothing
    /// until it is filled.
    pub fn new(observation_len: usize, action_len: usize, capacity: usize) -> Self {
        Self {
            observation_len,
            action_len,
            capacity: capacity.max(1),
            len: 0,
            next: 0,
            observations: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            next_observations: Vec::new(),
            discounts: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition; slices of the wrong length are the caller's bug and are cut or padded.
    pub fn push(&mut self, observation: &[f32], action: &[f32], reward: f32, next: &[f32], discount: f32) {
        let (o, a) = (self.observation_len, self.action_len);
        if self.len < self.capacity {
            self.observations.extend(fit(observation, o));
            self.actions.extend(fit(action, a));
            self.rewards.push(reward);
            self.next_observations.extend(fit(next, o));
            self.discounts.push(discount);
            self.len += 1;
        } else {
            let i = self.next;
            let put = |dst: &mut [f32], src| dst.iter_mut().zip(src).for_each(|(d, s)| *d = s);
            put(&mut self.observations[i * o..(i + 1) * o], fit(observation, o));
            put(&mut self.actions[i * a..(i + 1) * a], fit(action, a));
            self.rewards[i] = reward;
            put(&mut self.next_observations[i * o..(i + 1) * o], fit(next, o));
            self.discounts[i] = discount;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// The stored columns by name, for checkpoints.
    pub(crate) fn columns(&self) -> [(&'static str, &Vec<f32>); 5] {
        [
            ("observations", &self.observations),
            ("actions", &self.actions),
            ("rewards", &self.rewards),
            ("next_observations", &self.next_observations),
            ("discounts", &self.discounts),
        ]
    }

    /// [`Self::columns`] to fill from a checkpoint, before [`Self::restore_cursor`].
    pub(crate) fn columns_mut(&mut self) -> [(&'static str, &mut Vec<f32>); 5] {
        [
            ("observations", &mut self.observations),
            ("actions", &mut self.actions),
            ("rewards", &mut self.rewards),
            ("next_observations", &mut self.next_observations),
            ("discounts", &mut self.discounts),
        ]
    }

    /// Where the ring stands: transitions held, and the slot the next one goes to.
    pub(crate) fn cursor(&self) -> (usize, usize) {
        (self.len, self.next)
    }

    /// Sets the cursor after [`Self::columns_mut`] were filled; an error if they do not hold `len`
    /// transitions or the cursor is outside the capacity.
    pub(crate) fn restore_cursor(&mut self, (len, next): (usize, usize)) -> Result<(), String> {
        let (o, a) = (self.observation_len, self.action_len);
        let lengths = [len * o, len * a, len, len * o, len];
        let found = self.columns().map(|(_, v)| v.len());
        if len > self.capacity
            || next >= self.capacity
            || (len < self.capacity && next != len)
            || found != lengths
        {
            return Err(format!(
                "replay buffer of {len} transitions at {next} (capacity {}) with columns {found:?}",
                self.capacity
            ));
        }
        (self.len, self.next) = (len, next);
        Ok(())
    }

    /// `size` transitions drawn uniformly with replacement; `None` while the buffer is empty.
    pub fn sample(&self, size: usize, rng: &mut Rng) -> Option<Batch> {
        if self.is_empty() {
            return None;
        }
        let (o, a) = (self.observation_len, self.action_len);
        let mut batch = Batch {
            size,
            observations: Vec::with_capacity(size * o),
            actions: Vec::with_capacity(size * a),
            rewards: Vec::with_capacity(size),
            next_observations: Vec::with_capacity(size * o),
            discounts: Vec::with_capacity(size),
        };
        for _ in 0..size {
            let i = rng.below(self.len);
            batch.observations.extend_from_slice(&self.observations[i * o..(i + 1) * o]);
            batch.actions.extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            batch.rewards.push(self.rewards[i]);
            batch.next_observations.extend_from_slice(&self.next_observations[i * o..(i + 1) * o]);
            batch.discounts.push(self.discounts[i]);
        }
        Some(batch)
    }
}

fn fit(v: &[f32], n: usize) -> impl Iterator<Item = f32> + '_ {
    v.iter().copied().chain(std::iter::repeat(0.0)).take(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_overwrites_the_oldest() {
        let mut buffer = ReplayBuffer::new(1, 1, 3);
        for i in 0..5 {
            let x = i as f32;
            buffer.push(&[x], &[x], x, &[x + 1.0], if i == 4 { 0.0 } else { 0.99 });
        }
        assert_eq!(buffer.len(), 3);
        let batch = buffer.sample(200, &mut Rng::new(1)).unwrap_or_else(|| unreachable!());
        let mut seen: Vec<f32> = batch.rewards.clone();
        seen.sort_by(f32::total_cmp);
        seen.dedup();
        assert_eq!(seen, [2.0, 3.0, 4.0]);
        for (r, (n, d)) in batch.rewards.iter().zip(batch.next_observations.iter().zip(&batch.discounts)) {
            assert_eq!(*n, r + 1.0);
            assert_eq!(*d, if *r == 4.0 { 0.0 } else { 0.99 });
        }
    }
}
