"""Load a saved population and draw its learned paths.

    python examples/python/draw_paths.py                    # trains a small grid run first
    python examples/python/draw_paths.py runs/x/repeat-0/snapshot-100.json

A file of a run directory (`checkpoint.json`, `snapshot-<T>.json`) or one
written by `Engine.save` loads with `stcs.Engine.load`; each exploit trial
with `path=True` gives the true states visited. With matplotlib the paths of
8 exploit trials are drawn to paths.png next to the file (first two state
variables); without it they are printed.
"""

import sys
import tempfile
from pathlib import Path

import stcs


def main():
    if len(sys.argv) > 1:
        path = Path(sys.argv[1])
    else:
        out = Path(tempfile.mkdtemp()) / "run"
        cfg = stcs.config("smoke", repeats=1)
        stcs.run(cfg, out=out)
        path = out / "repeat-0" / "snapshot-100.json"
        print(f"trained the smoke preset: {path}")
    e = stcs.Engine.load(path)
    print(e)
    pop = e.population()
    print(f"{len(pop['cls'])} macroclassifiers, numerosity {pop['numerosity']}")
    paths = []
    for _ in range(8):
        r = e.trial("exploit", path=True)
        paths.append((r, [p["state"] for p in r["path"]]))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        for r, states in paths:
            print(f"{r['macro_steps']} macro steps, goal {r['reached_goal']}: "
                  f"{states[0]} -> {states[-1]}")
        return
    fig, ax = plt.subplots(figsize=(5, 5))
    for r, states in paths:
        xs = [s[0] for s in states]
        ys = [s[1] for s in states]
        ax.plot(xs, ys, lw=1)
        ax.plot(xs[:1], ys[:1], "ko", ms=3)
    ax.set_title(f"{path.name}: 8 exploit trials")
    fig.tight_layout()
    png = path.with_name("paths.png")
    fig.savefig(png, dpi=120)
    print(f"paths: {png}")


if __name__ == "__main__":
    main()
