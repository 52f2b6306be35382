#!/usr/bin/env python3
"""Per repeat, the first trial from which no later exploit macro-step
window exceeds a bound (the run has settled); then mean and median over
repeats, and Welch's two-tailed P against the first run. A repeat that
never settles counts as its last trial.

Usage: python3 docs/scripts/settle.py BOUND BASELINE_RUN RUN...

Reads RUN/repeat-*/metrics.csv (column exploit_macro_steps) of the
finished repeats. Needs scipy (`pip install scipy`).
"""
import statistics as st
import sys

from scipy import stats

from runs import metrics


def settled(rows, bound):
    """The trial of the first row after which every row is within bound."""
    t = int(rows[-1]["trial"])
    for r in reversed(rows):
        if float(r["exploit_macro_steps"]) > bound:
            break
        t = int(r["trial"])
    return t


bound = float(sys.argv[1])
runs = sys.argv[2:]
base = [settled(rows, bound) for rows in metrics(runs[0])]
for run in runs:
    v = [settled(rows, bound) for rows in metrics(run)]
    p = stats.ttest_ind(v, base, equal_var=False).pvalue if run != runs[0] else float("nan")
    print(f"{run}: n={len(v)} settled at or below {bound:g} from trial {st.mean(v):.0f} "
          f"(median {st.median(v):.0f}), P = {p:.2g}; per repeat {v}")
