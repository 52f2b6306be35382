"""Run a preset from Python and plot its learning curve.

    python examples/python/run_preset.py              # the smoke preset
    python examples/python/run_preset.py mountain-car --trials 1000 --repeats 2

Writes the run directory (as `stcs run` does) and, if matplotlib is
installed, <run>/curve.png: exploit macro steps per metrics row, one line per
repeat.
"""

import argparse

import numpy as np

import stcs


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("preset", nargs="?", default="smoke")
    p.add_argument("--trials", type=int)
    p.add_argument("--repeats", type=int)
    p.add_argument("--out")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, e.g. engine.population=500 (values as TOML)")
    a = p.parse_args()
    overrides = {}
    for kv in a.set:
        key, _, value = kv.partition("=")
        overrides[key] = _value(value)
    cfg = stcs.config(a.preset, overrides)
    run = stcs.run(cfg, out=a.out, trials=a.trials, repeats=a.repeats)
    m = run.metrics
    repeat = np.asarray(m["repeat"])
    trial = np.asarray(m["trial"])
    steps = np.asarray(m["exploit_macro_steps"])
    for k in np.unique(repeat):
        last = steps[repeat == k][-1]
        print(f"repeat {k}: final exploit macro steps {last:.2f}")
    print(f"run directory: {run.dir}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in np.unique(repeat):
        ax.plot(trial[repeat == k], steps[repeat == k], label=f"repeat {k}")
    ax.set_xlabel("trial")
    ax.set_ylabel("exploit macro steps")
    ax.set_title(cfg.name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(run.dir / "curve.png", dpi=120)
    print(f"plot: {run.dir / 'curve.png'}")


def _value(text):
    """A --set value: int, float, bool or else a string."""
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text in ("true", "false"):
        return text == "true"
    return text.strip('"')


if __name__ == "__main__":
    main()
