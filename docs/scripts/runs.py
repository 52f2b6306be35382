"""What the analysis scripts share: a run directory's repeats and their
metrics, and exploit trials from the final populations.

A run directory is what `stcs run` writes (RUN_DIR/repeat-*/) or one cell of
a sweep (SWEEP_DIR/cells/NAME). A repeat is finished when it has a
result.json. `exploit_trials` needs the `stcs` Python package
(`pip install ./crates/stcs-py`); the rest only the standard library.
"""
import csv
import glob
import os
import statistics as st


def sd(xs):
    """Sample standard deviation, 0 for fewer than two values."""
    return st.stdev(xs) if len(xs) > 1 else 0.0


def repeats(run, finished=True):
    """The repeat directories of a run, in order; only the finished ones
    unless `finished` is false."""
    dirs = sorted(glob.glob(os.path.join(run, "repeat-*")))
    return [d for d in dirs if not finished or os.path.exists(os.path.join(d, "result.json"))]


def metrics(run, finished=True):
    """The metrics rows (dicts by column name) of each repeat with any."""
    out = []
    for d in repeats(run, finished):
        path = os.path.join(d, "metrics.csv")
        if os.path.exists(path):
            with open(path) as f:
                rows = list(csv.DictReader(f))
            if rows:
                out.append(rows)
    return out


def exploit_trials(run, n):
    """`n` exploit trials with paths from each finished repeat's checkpoint
    (its last trial), as the result dicts of `stcs.Engine.trial`. With
    `learn_in_exploit` the trials learn, as they did in the run."""
    import stcs

    for d in repeats(run):
        engine = stcs.Engine.load(os.path.join(d, "checkpoint.json"))
        for _ in range(n):
            yield engine.trial("exploit", path=True)


def count_trial(counter, r):
    """Add one trial's timeout, in-[A] action switches and drops by cause to
    `counter` (a collections.Counter)."""
    counter["timeouts"] += not r["reached_goal"]
    counter["action switches"] += r["action_switches"]
    for cause, k in r["drops"].items():
        counter["drops: " + cause] += k
