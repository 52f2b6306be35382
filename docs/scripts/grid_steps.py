#!/usr/bin/env python3
"""Where a grid run's macro steps above the optimum come from.

Usage: python3 docs/scripts/grid_steps.py RUN_DIR [TRIALS]

Loads each finished repeat's checkpoint (RUN_DIR/repeat-*/checkpoint.json,
its last trial) with the `stcs` Python package
(`pip install ./crates/stcs-py`) and runs TRIALS exploit trials (default
100) from it. Each trial's start gives its optimum: T = floor((goal - x -
y) / step) + 1 agent steps, ceil(T / t_drop) macro steps (the formula of
docs/investigations/optima.md, for steps up to 0.1). Prints, per trial:
macro and agent steps against the optimum, drops by cause, in-[A] action
switches; and, per agent step, the share of each move and of moves a wall
blocked. With `learn_in_exploit` the trials learn, as they did in the run.
"""
import collections
import math
import os
import sys
import tomllib

from runs import count_trial, exploit_trials


def main():
    run = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    with open(os.path.join(run, "config.toml"), "rb") as f:
        cfg = tomllib.load(f)
    env = cfg.get("environment", {})
    step = env.get("step", 0.05)
    goal = env.get("goal", 1.9)
    t_drop = cfg.get("engine", {}).get("t_drop", 20)
    per_trial = collections.Counter()
    per_step = collections.Counter()
    trials = steps = 0
    for r in exploit_trials(run, n):
        path = r["path"]
        x, y = path[0]["state"]
        t_opt = math.floor((goal - x - y) / step + 1e-9) + 1
        trials += 1
        per_trial["macro steps"] += r["macro_steps"]
        per_trial["optimal macro steps"] += math.ceil(t_opt / t_drop)
        per_trial["agent steps"] += r["agent_steps"]
        per_trial["optimal agent steps"] += t_opt
        count_trial(per_trial, r)
        for a, b in zip(path, path[1:]):
            move = "NESW"[b["action"]]
            steps += 1
            per_step[move] += 1
            if a["state"] == b["state"]:
                per_step["blocked " + move] += 1
    print(f"{run}: {trials} exploit trials, {steps} agent steps")
    for k, v in per_trial.items():
        print(f"  per trial  {k:22s} {v / trials:9.3f}")
    for k in sorted(per_step):
        print(f"  per step   {k:22s} {per_step[k] / steps:9.3f}")


if __name__ == "__main__":
    main()
