#!/usr/bin/env python3
"""Per repeat, the mean of a run's exploit macro-step windows after trial T;
then mean ± sd over repeats, and Welch's two-tailed P against the first run.

Usage: python3 docs/scripts/compare_windows.py T BASELINE_RUN RUN...

Reads RUN/repeat-*/metrics.csv (column exploit_macro_steps) and
RUN/repeat-*/result.json (final hidden neurons). Needs scipy
(`pip install scipy`) for the t distribution.
"""
import glob
import json
import statistics as st
import sys

from scipy import stats

from runs import metrics, sd


def per_repeat(run, after):
    out = []
    for rows in metrics(run, finished=False):
        rows = [r for r in rows if int(r["trial"]) > after]
        if rows:
            out.append(st.mean(float(r["exploit_macro_steps"]) for r in rows))
    return out


def hidden(run):
    rows = [json.load(open(p))["final_row"] for p in sorted(glob.glob(f"{run}/repeat-*/result.json"))]
    return st.mean(r["hidden_neurons"] for r in rows) if rows else float("nan")


after = int(sys.argv[1])
runs = sys.argv[2:]
base = per_repeat(runs[0], after)
for run in runs:
    v = per_repeat(run, after)
    p = stats.ttest_ind(v, base, equal_var=False).pvalue if run != runs[0] else float("nan")
    print(f"{run}: n={len(v)} window mean {st.mean(v):.2f} ± {sd(v):.2f}, P = {p:.2f}, "
          f"final hidden neurons {hidden(run):.1f}; per repeat {[round(x, 1) for x in v]}")
