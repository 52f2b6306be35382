#!/usr/bin/env python3
"""Final exploit macro and agent steps (mean ± sample sd over repeats) and the
window means of exploit macro steps (mean over repeats), for each run.

Usage: python3 docs/scripts/finals.py RUN_DIR...

Reads RUN_DIR/repeat-*/metrics.csv (by column name).
"""
import csv
import glob
import statistics as st
import sys


def sd(xs):
    return st.stdev(xs) if len(xs) > 1 else 0.0


for run in sys.argv[1:]:
    repeats = [list(csv.DictReader(open(p))) for p in sorted(glob.glob(f"{run}/repeat-*/metrics.csv"))]
    repeats = [r for r in repeats if r]
    if not repeats:
        print(f"{run}: no metrics")
        continue
    macro = [float(r[-1]["exploit_macro_steps"]) for r in repeats]
    agent = [float(r[-1]["exploit_agent_steps"]) for r in repeats]
    n = min(len(r) for r in repeats)
    windows = [st.mean(float(r[i]["exploit_macro_steps"]) for r in repeats) for i in range(n)]
    print(
        f"{run}: final macro steps {st.mean(macro):.1f} ± {sd(macro):.1f} "
        f"({', '.join(f'{m:.1f}' for m in macro)}), agent steps {st.mean(agent):.0f} ± {sd(agent):.0f}; "
        f"window means {', '.join(f'{w:.0f}' for w in windows)}"
    )
