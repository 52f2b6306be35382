"""A custom environment written in Python, learned by Spiking TCS.

The environment follows Gymnasium's API (reset(seed=...) -> (obs, info),
step(action) -> (obs, reward, terminated, truncated, info)); it needs no
gymnasium import. Here: a point on a line in [0, 1] moves left or right by
0.05 per step; reaching x >= 0.95 pays 100 and ends the trial (terminated);
after 200 steps the trial is cut (truncated).

    python examples/python/custom_env.py
"""

import random

import numpy as np

import stcs


class Line:
    """A 1-D corridor with the goal at the right end."""

    def __init__(self):
        self.rng = random.Random()
        self.x = 0.0
        self.t = 0

    def reset(self, seed=None, options=None):
        # stcs passes a seed drawn from its own generator at every trial,
        # so runs replay from the engine's seed.
        self.rng.seed(seed)
        self.x = self.rng.uniform(0.0, 0.8)
        self.t = 0
        return np.array([self.x]), {}

    def step(self, action):
        self.x = min(1.0, max(0.0, self.x + (0.05 if action == 1 else -0.05)))
        self.t += 1
        terminated = self.x >= 0.95
        reward = 100.0 if terminated else 0.0
        truncated = self.t >= 200 and not terminated
        return np.array([self.x]), reward, terminated, truncated, {}


def main():
    # eps0 is absolute: about 1 % of the largest reward (100 here).
    cfg = stcs.config(
        "mountain-car",
        {"engine.population": 200, "engine.eps0": 1.0, "engine.t_drop": 10, "trials": 400, "metrics_interval": 50},
    )
    # No observation_space / action_space on this object: give the bounds and
    # the number of actions (0 = left, 1 = right).
    e = stcs.Engine(cfg, Line(), seed=1, bounds=[(0.0, 1.0)], n_actions=2, names=["x"])
    m = e.run()
    for t, s in zip(np.asarray(m["trial"]), np.asarray(m["exploit_agent_steps"])):
        print(f"trial {t:4d}: exploit agent steps {s:6.1f}")
    r = e.trial("exploit", path=True)
    xs = [p["state"][0] for p in r["path"]]
    print(f"one exploit trial: {r['agent_steps']} steps from x = {xs[0]:.3f} to x = {xs[-1]:.3f}, "
          f"goal reached: {r['reached_goal']}")


if __name__ == "__main__":
    main()
