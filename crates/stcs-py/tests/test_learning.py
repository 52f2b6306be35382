"""Small runs on Gymnasium tasks learn: measurably better than a uniform
random policy, on fixed seeds (each test takes seconds on one core)."""

import numpy as np
import pytest

import stcs

gym = pytest.importorskip("gymnasium")

CARTPOLE_BOUNDS = [(-2.4, 2.4), (-3.0, 3.0), (-0.21, 0.21), (-3.5, 3.5)]


def random_episode_lengths(env, episodes, seed):
    rng = np.random.default_rng(seed)
    lengths = []
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        n = 0
        while True:
            _, _, term, trunc, _ = env.step(int(rng.integers(env.action_space.n)))
            n += 1
            if term or trunc:
                break
        lengths.append(n)
    return np.array(lengths)


def test_cartpole_learns():
    """CartPole-v1 pays +1 per step, which enters the targets; the pole
    falling is `terminated`, 500 steps `truncated`. eps0 = 1 suits rewards
    of this size (the default 10 is for a reward of 1000)."""
    cfg = stcs.config(
        "mountain-car",
        {"representation": "mlp", "engine.population": 200, "engine.t_drop": 5, "engine.eps0": 1.0,
         "trials": 1000, "metrics_interval": 50},
    )
    e = stcs.Engine(cfg, gym.make("CartPole-v1"), seed=1, bounds=CARTPOLE_BOUNDS)
    m = e.run()
    steps = np.asarray(m["exploit_agent_steps"], dtype=float)
    learned = steps[len(steps) // 2:].mean()  # exploit trials of the second half
    rand = random_episode_lengths(gym.make("CartPole-v1"), 100, seed=1000).mean()
    assert rand < 30
    assert learned > 1.5 * rand, (learned, rand)


def test_mountain_car_v0_learns():
    """MountainCar-v0 pays -1 per step; with a 1000-step limit a uniform
    random policy never reaches the goal, while greedy (exploit) trials of a
    small Spiking TCS run do."""
    limit = 1000
    cfg = stcs.config("mountain-car", {"engine.population": 200, "engine.eps0": 1.0})
    e = stcs.Engine(cfg, gym.make("MountainCar-v0", max_episode_steps=limit), seed=1)
    reached = []
    for _ in range(100):
        e.trial("explore")
        r = e.trial("exploit")
        reached.append(r["reached_goal"])
        assert r["agent_steps"] <= limit
    rand = random_episode_lengths(gym.make("MountainCar-v0", max_episode_steps=limit), 30, seed=1000)
    assert (rand == limit).all()  # random: never
    assert np.mean(reached) >= 0.1, np.mean(reached)


def test_six_actions_learn(six_action_lock):
    """A gymnasium.Env with Discrete(6): the engine gives the networks three
    action bits, decoded as a binary number (codes 6 and 7 advocate
    nothing), and learns which action opens the lock at each of six dial
    positions; a uniform random policy needs 6 steps on average."""
    cfg = stcs.config(
        "mountain-car",
        {"representation": "mlp", "engine.population": 400, "engine.eps0": 1.0,
         "engine.t_drop": 1, "engine.max_macro_steps": 30},
    )
    e = stcs.Engine(cfg, six_action_lock(), seed=1)
    assert e.config.to_dict()["engine"]["net"]["action_bits"] == 3
    steps = []
    for _ in range(1500):
        e.trial("explore")
        steps.append(e.trial("exploit")["agent_steps"])
    learned = np.mean(steps[-300:])
    env = six_action_lock()
    rand = random_episode_lengths(gym.wrappers.TimeLimit(env, 30), 1000, seed=1000).mean()
    assert 5.0 < rand < 7.0
    assert learned < rand / 2, (learned, rand)
