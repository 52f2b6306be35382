#!/usr/bin/env python3
"""Final exploit macro and agent steps (mean ± sample sd over repeats), the
range of final macroclassifier counts, and the window means of exploit macro
steps (mean over repeats), for each run.

Usage: python3 docs/scripts/finals.py [--after T] RUN_DIR...

With --after T it also prints the mean of the window means of the windows
ending after trial T. Reads RUN_DIR/repeat-*/metrics.csv (by column name).
"""
import statistics as st
import sys

from runs import metrics, sd

args = sys.argv[1:]
after = None
if args[:1] == ["--after"]:
    after = int(args[1])
    args = args[2:]

for run in args:
    repeats = metrics(run, finished=False)
    if not repeats:
        print(f"{run}: no metrics")
        continue
    macro = [float(r[-1]["exploit_macro_steps"]) for r in repeats]
    agent = [float(r[-1]["exploit_agent_steps"]) for r in repeats]
    macrocl = [int(r[-1]["macroclassifiers"]) for r in repeats]
    n = min(len(r) for r in repeats)
    windows = [st.mean(float(r[i]["exploit_macro_steps"]) for r in repeats) for i in range(n)]
    late = ""
    if after is not None:
        tail = [w for i, w in enumerate(windows) if int(repeats[0][i]["trial"]) > after]
        late = f"; mean of the windows after trial {after}: {st.mean(tail):.1f}" if tail else ""
    print(
        f"{run}: final macro steps {st.mean(macro):.1f} ± {sd(macro):.1f} "
        f"({', '.join(f'{m:.1f}' for m in macro)}), agent steps {st.mean(agent):.0f} ± {sd(agent):.0f}, "
        f"macroclassifiers {min(macrocl)}–{max(macrocl)}; "
        f"window means {', '.join(f'{w:.0f}' for w in windows)}{late}"
    )
