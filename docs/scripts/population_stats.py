#!/usr/bin/env python3
"""Experience and prediction error of a run's final populations.

Usage: population_stats.py RUN_DIR|FILE [...]

For every repeat-K/population.json under each run directory (or for each
population.json, snapshot-T.json or checkpoint.json file named), prints the
numerosity-weighted mean prediction error of all micro-classifiers and
the share of them with an error below eps0 = 10 (fully accurate), the
same error for those with experience <= 20, > 20 and > 100; the share of the
population in each experience band; and the mean error of classifiers
with experience > 100 by hidden layer size (8 stands for 8 or more).
A second line gives, by hidden layer size (10 stands for 10 or more), the
share of the population, the mean action-set size estimate and the mean
experience. A third gives the population's numerosity and macroclassifier
count and the mean hidden layer size (numerosity-weighted) of all
classifiers, of those with experience > 20 and of the 500 macroclassifiers
with the highest fitness x numerosity. A fourth, the health of fitness:
Spearman's rank correlation of error with fitness per micro-classifier
(fitness / numerosity) over the macroclassifiers with experience >= 20,
which XCS needs negative (accurate classifiers fitter), and the share of
all fitness held by those that could subsume (experience > 20 and error
below eps0 = 10). Needs scipy (`pip install scipy`).
"""

import json
import sys
from collections import defaultdict
from pathlib import Path

from scipy.stats import spearmanr


def weighted(cls):
    n = sum(c["numerosity"] for c in cls)
    if n == 0:
        return 0, float("nan")
    return n, sum(c["error"] * c["numerosity"] for c in cls) / n


def classifiers(path):
    data = json.loads(path.read_text())
    if "cls" in data:
        return data["cls"]
    return data["engine"]["population"]["cls"]  # a snapshot or checkpoint


def report(path):
    cls = classifiers(path)
    total, err = weighted(cls)
    bands = [
        ("exp<=20", [c for c in cls if c["experience"] <= 20]),
        ("exp>20", [c for c in cls if c["experience"] > 20]),
        ("exp>100", [c for c in cls if c["experience"] > 100]),
    ]
    accurate = sum(c["numerosity"] for c in cls if c["error"] < 10.0)
    parts = [f"all: n={total} err={err:.1f} err<10: {100 * accurate / total:.1f}%"]
    for name, sel in bands:
        n, e = weighted(sel)
        parts.append(f"{name}: {100 * n / total:.1f}% err={e:.1f}")
    by_h = defaultdict(list)
    for c in bands[2][1]:
        by_h[min(len(c["net"]["neurons"]), 8)].append(c)
    hs = " ".join(f"h{h}:{weighted(v)[1]:.0f}" for h, v in sorted(by_h.items()))
    print(f"{path.parent}/{path.name}: " + " | ".join(parts) + (f" | exp>100 by hidden: {hs}" if hs else ""))
    layers = defaultdict(list)
    for c in cls:
        layers[min(len(c["net"]["neurons"]), 10)].append(c)
    cells = []
    for h, sel in sorted(layers.items()):
        n = sum(c["numerosity"] for c in sel)
        size = sum(c["set_size"] * c["numerosity"] for c in sel) / n
        exp = sum(c["experience"] * c["numerosity"] for c in sel) / n
        cells.append(f"h{h}: {100 * n / total:.0f}% as={size:.0f} exp={exp:.1f}")
    print("    by hidden: " + " ".join(cells))

    def hidden(sel):
        n = sum(c["numerosity"] for c in sel)
        return sum(len(c["net"]["neurons"]) * c["numerosity"] for c in sel) / n if n else float("nan")

    fittest = sorted(cls, key=lambda c: -c["fitness"] * c["numerosity"])[:500]
    print(
        f"    numerosity {total}, macroclassifiers {len(cls)}; hidden: all {hidden(cls):.2f}, "
        f"exp>20 {hidden(bands[1][1]):.2f}, the 500 fittest {hidden(fittest):.2f}"
    )
    seasoned = [c for c in cls if c["experience"] >= 20]
    rho = (
        spearmanr([c["error"] for c in seasoned], [c["fitness"] / c["numerosity"] for c in seasoned]).statistic
        if len(seasoned) >= 3
        else float("nan")
    )
    fit = sum(c["fitness"] for c in cls)
    could = sum(c["fitness"] for c in cls if c["experience"] > 20 and c["error"] < 10.0)
    print(
        f"    fitness: spearman(error, F/n) over exp>=20 ({len(seasoned)}) {rho:+.2f}; "
        f"share held by those that could subsume {100 * could / fit if fit else float('nan'):.1f}%"
    )


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__.strip().splitlines()[2])
    for run in sys.argv[1:]:
        if Path(run).is_file():
            report(Path(run))
            continue
        files = sorted(Path(run).glob("repeat-*/population.json"))
        if not files:
            sys.exit(f"{run}: no repeat-*/population.json")
        for f in files:
            report(f)


if __name__ == "__main__":
    main()
