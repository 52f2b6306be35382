#!/usr/bin/env python3
"""Loops in a sweep's cells: 50-trial windows of exploit macro steps above a
level after a trial, per cell.

Usage: python3 docs/scripts/loops.py SWEEP_DIR [--after 3000] [--above 3]

Reads SWEEP_DIR/cells/*/repeat-*/metrics.csv of the finished repeats (those
with a result.json). Prints per cell: the final macro steps (mean ± sd over
repeats), the number of windows above the level after the trial summed over
repeats, the repeats with none, the highest such window (mean ± sd, range)
and the final hidden neurons.
"""
import glob
import os
import statistics as st
import sys

from runs import metrics, sd


def arg(name, default):
    return type(default)(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def main():
    sweep = sys.argv[1]
    after, above = arg("--after", 3000), arg("--above", 3.0)
    for cell in sorted(glob.glob(os.path.join(sweep, "cells", "*"))):
        highs, counts, finals, hidden = [], [], [], []
        for rows in metrics(cell):
            late = [float(r["exploit_macro_steps"]) for r in rows if int(r["trial"]) > after]
            if not late:
                last = rows[-1]["trial"] if rows else 0
                sys.exit(f"{cell}: a repeat ends at trial {last}, not after trial {after}: pass a smaller --after")
            highs.append(max(late))
            counts.append(sum(v > above for v in late))
            finals.append(float(rows[-1]["exploit_macro_steps"]))
            hidden.append(float(rows[-1]["hidden_neurons"]))
        if not highs:
            continue
        print(
            f"{os.path.basename(cell)}: n={len(highs)} final {st.mean(finals):.2f} ± {sd(finals):.2f}; "
            f"windows above {above} after trial {after}: {sum(counts)}, "
            f"repeats with none {sum(c == 0 for c in counts)}/{len(counts)}; "
            f"highest {st.mean(highs):.2f} ± {sd(highs):.2f} ({min(highs):.2f}-{max(highs):.2f}); "
            f"hidden {st.mean(hidden):.2f}"
        )


if __name__ == "__main__":
    main()
