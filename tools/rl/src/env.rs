//! What an environment offers the trainer.

/// The result of one [`Env::step`].
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub observation: Vec<f32>,
    pub reward: f32,
    /// A true terminal state: its value is zero, the target does not bootstrap.
    pub terminated: bool,
    /// Cut off by a time limit: the state still has a value, the target bootstraps from it.
    pub truncated: bool,
}

/// An episodic task with continuous actions in [-1, 1].
pub trait Env: Send {
    /// The env's own summary of an episode (reward terms, speeds ...), taken when it ends.
    type Episode: Send;
    fn observation_len(&self) -> usize;
    /// Actions are in [-1, 1].
    fn action_len(&self) -> usize;
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    fn step(&mut self, action: &[f32]) -> Step;
    /// Called when an episode ends, before the next reset.
    fn episode(&self) -> Self::Episode;
}
