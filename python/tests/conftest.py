import numpy as np
import pytest


@pytest.fixture
def sine_actions():
    """A serpenoid-like action sequence: `steps` rows of `action_len` values in [-1, 1]."""

    def make(steps: int, action_len: int, rows: int = 1) -> np.ndarray:
        t = np.arange(steps, dtype=np.float32)[:, None, None] * 0.02
        joint = np.arange(action_len, dtype=np.float32)[None, None, :]
        env = np.arange(rows, dtype=np.float32)[None, :, None]
        return np.sin(2 * np.pi * 0.8 * t + joint + env).astype(np.float32)

    return make
