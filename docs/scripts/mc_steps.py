#!/usr/bin/env python3
"""Which mountain-car trials are long: exploit trials from a run's final
populations, by start.

Usage: python3 docs/scripts/mc_steps.py RUN_DIR [TRIALS]

Loads each finished repeat's checkpoint (RUN_DIR/repeat-*/checkpoint.json,
its last trial) with the `stcs` Python package (`pip install
./crates/stcs-py`) and runs TRIALS exploit trials (default 100) from it.
Prints the distribution of macro and agent steps per trial (mean, median,
90th percentile), the share of trials above 10 macro steps and the mean of
the others, drops by cause and the action mix; then the share of long
trials (above 10 macro steps) by start position and start velocity (6 x 4
bins over x in [-1.2, 0.6), v in [-0.07, 0.07]), with the trial count of
each bin in brackets.
"""
import collections
import statistics as st
import sys

from runs import count_trial, exploit_trials

LONG = 10


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main():
    run = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    macro, agent, starts = [], [], []
    per_trial, moves = collections.Counter(), collections.Counter()
    for r in exploit_trials(run, n):
        macro.append(r["macro_steps"])
        agent.append(r["agent_steps"])
        starts.append((*r["path"][0]["state"], r["macro_steps"]))
        count_trial(per_trial, r)
        for p in r["path"][1:]:
            moves[("backward", "coast", "forward")[p["action"]]] += 1
    t, steps = len(macro), sum(moves.values())
    print(f"{run}: {t} exploit trials")
    for name, xs in (("macro steps", macro), ("agent steps", agent)):
        print(f"  {name}: mean {st.mean(xs):.2f}, median {pct(xs, 0.5)}, 90th percentile {pct(xs, 0.9)}")
    short = [m for m in macro if m <= LONG]
    print(f"  above {LONG} macro steps: {1 - len(short) / t:.3f} of trials; the others average {st.mean(short):.2f}")
    for k, v in per_trial.items():
        print(f"  per trial {k}: {v / t:.3f}")
    print("  moves: " + ", ".join(f"{k} {v / steps:.3f}" for k, v in sorted(moves.items())))
    bins = collections.defaultdict(lambda: [0, 0])
    for x, v, m in starts:
        key = (min(5, int((x + 1.2) / 0.3)), min(3, int((v + 0.07) / 0.035)))
        bins[key][0] += 1
        bins[key][1] += m > LONG
    print(f"  share above {LONG} macro steps by start (rows x, columns v):")
    print("                " + "".join(f"{-0.07 + j * 0.035:+.3f}..{-0.035 + j * 0.035:+.3f}  " for j in range(4)))
    for i in range(6):
        cells = []
        for j in range(4):
            n_, long_ = bins[(i, j)]
            cells.append(f"{long_ / n_:.2f} ({n_:3d})   " if n_ else "   -          ")
        print(f"  x {-1.2 + i * 0.3:+.1f}..{-0.9 + i * 0.3:+.1f}  " + "".join(cells))


if __name__ == "__main__":
    main()
