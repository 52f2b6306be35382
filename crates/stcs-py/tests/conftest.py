"""Shared fixtures: the `stcs` binary for the Python == CLI comparisons, and a
six-action Gymnasium task."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def stcs_bin():
    """The built `stcs` binary: $STCS_BIN (must exist when set), else
    target/release/stcs of the repository, else `stcs` on PATH."""
    env = os.environ.get("STCS_BIN")
    if env:
        assert Path(env).is_file(), f"STCS_BIN={env} does not exist"
        return env
    local = REPO / "target" / "release" / "stcs"
    if local.is_file():
        return str(local)
    found = shutil.which("stcs")
    if not found:
        pytest.skip("no stcs binary: build it with `cargo build --release -p stcs-cli` or set STCS_BIN")
    return found


@pytest.fixture
def six_action_lock():
    """A Gymnasium env class with Discrete(6): only action `target` (shown
    as the observation `target + 0.5`) ends the trial, with reward 100; any
    other action draws a new target. A uniform random policy needs 6 steps
    on average."""
    gym = pytest.importorskip("gymnasium")

    class Lock(gym.Env):
        observation_space = gym.spaces.Box(0.0, 6.0, shape=(1,), dtype=np.float64)
        action_space = gym.spaces.Discrete(6)

        def reset(self, seed=None, options=None):
            super().reset(seed=seed)
            self.target = int(self.np_random.integers(6))
            return np.array([self.target + 0.5]), {}

        def step(self, a):
            if a == self.target:
                return np.array([self.target + 0.5]), 100.0, True, False, {}
            self.target = int(self.np_random.integers(6))
            return np.array([self.target + 0.5]), 0.0, False, False, {}

    return Lock
