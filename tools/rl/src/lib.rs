//! Off-policy actor-critic reinforcement learning for the snake trainer (work in progress).
