#!/usr/bin/env python3
"""Network structure by lineage depth (GA generation) in saved populations.

Usage: lineage.py RUN_DIR|FILE [...] [--band 5]

For every repeat-K/population.json under each run directory (or for each
population.json, snapshot-T.json or checkpoint.json file named), prints the
numerosity-weighted mean generation (0 = covered), connectivity (enabled
connection sites over all sites, hidden-layer biases left out), hidden
neurons and connection-toggle rate tau; then the same by band of
generations (`--band` wide; the last band also holds everything deeper).

The paper's connection operator toggles every site with probability tau
in each offspring, so without selection connectivity drifts to 50 % with
lineage depth: the bands show how far selection holds it above that.
"""

import sys
from collections import defaultdict
from pathlib import Path

from population_stats import classifiers

SITES = ("input_hidden", "hidden_hidden", "hidden_output")


def structure(c):
    net = c["net"]
    sites = [w for key in SITES for w in net.get(key, [])]
    conn = sum(w is not None for w in sites) / len(sites) if sites else float("nan")
    return conn, len(net.get("neurons", [])) or len(net.get("hidden_bias", [])), net["rates"]["tau"]


def report(path, band, deepest):
    cls = classifiers(path)
    rows = defaultdict(lambda: [0, 0.0, 0.0, 0.0, 0.0])
    total = [0, 0.0, 0.0, 0.0, 0.0]
    for c in cls:
        n, g = c["numerosity"], c.get("generation", 0)
        conn, hidden, tau = structure(c)
        for acc in (rows[min(g // band, deepest)], total):
            acc[0] += n
            acc[1] += g * n
            acc[2] += conn * n
            acc[3] += hidden * n
            acc[4] += tau * n
    n = total[0]
    if n == 0:
        print(f"{path.parent}/{path.name}: empty population")
        return
    print(
        f"{path.parent}/{path.name}: n={n} generation {total[1] / n:.1f} "
        f"connectivity {total[2] / n:.3f} hidden {total[3] / n:.2f} tau {total[4] / n:.3f}"
    )
    for b in sorted(rows):
        k, _, conn, hidden, tau = rows[b]
        hi = "+" if b == deepest else f"-{(b + 1) * band - 1}"
        print(
            f"  generations {b * band}{hi}: share {k / n:.3f} connectivity {conn / k:.3f} "
            f"hidden {hidden / k:.2f} tau {tau / k:.3f}"
        )


def main():
    args = sys.argv[1:]
    band = 5
    if "--band" in args:
        i = args.index("--band")
        band = int(args[i + 1])
        del args[i : i + 2]
    if band < 1:
        sys.exit("lineage.py: --band must be at least 1")
    for a in args:
        p = Path(a)
        files = sorted(p.glob("repeat-*/population.json")) if p.is_dir() else [p]
        for f in files:
            report(f, band, 30 // band)


if __name__ == "__main__":
    main()
