#!/usr/bin/env python3
"""Mean and max of a metrics column over trial ranges, per repeat of a run.

usage: python3 docs/scripts/window_means.py RUN_DIR [COLUMN] [EDGES]

COLUMN defaults to exploit_macro_steps; EDGES (comma-separated trial numbers,
default 0,1500,3000,6000,10000,15000,20000) bound the ranges (a, b]. Also
prints the first trial at which numerosity reached 97.5 % of the population
bound N (`engine.population` in RUN_DIR/config.toml): the population is full.
Reads RUN_DIR/config.toml and RUN_DIR/repeat-*/metrics.csv.
"""
import csv
import glob
import sys
import tomllib

run = sys.argv[1]
column = sys.argv[2] if len(sys.argv) > 2 else "exploit_macro_steps"
edges = [int(e) for e in (sys.argv[3] if len(sys.argv) > 3 else "0,1500,3000,6000,10000,15000,20000").split(",")]
with open(f"{run}/config.toml", "rb") as f:
    bound = tomllib.load(f)["engine"]["population"]
for path in sorted(glob.glob(f"{run}/repeat-*/metrics.csv")):
    rows = list(csv.DictReader(open(path)))
    pts = [(int(r["trial"]), float(r[column])) for r in rows]
    full = next((int(r["trial"]) for r in rows if float(r["numerosity"]) >= 0.975 * bound), "never")
    cells = []
    for a, b in zip(edges, edges[1:]):
        v = [x for t, x in pts if a < t <= b]
        cells.append(f"{a + 1}-{b}: {sum(v) / len(v):.2f} (max {max(v):.1f})" if v else f"{a + 1}-{b}: -")
    name = path.split("/")[-2]
    print(f"{name} (last trial {pts[-1][0]}, full at {full}): " + " | ".join(cells))
