"""The same config and seed give the same metrics from Python as from the CLI."""

import csv
import subprocess

import numpy as np

import stcs


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        del r["elapsed_s"]
    return rows


def frame_rows(m):
    cols = [c for c in stcs.METRICS_COLUMNS if c != "elapsed_s"]
    data = {c: np.asarray(m[c]) for c in cols}
    return data, cols


def test_run_equals_cli(tmp_path, stcs_bin):
    cfg = stcs.config("smoke", repeats=2, trials=50)
    py = stcs.run(cfg, out=tmp_path / "py", threads=1)
    subprocess.run(
        [stcs_bin, "run", "smoke", "--repeats", "2", "--trials", "50", "--out", str(tmp_path / "cli"),
         "--threads", "2", "--quiet"],
        check=True, capture_output=True,
    )
    assert (py.dir / "config.toml").read_text() == (tmp_path / "cli" / "config.toml").read_text()
    for k in range(2):
        a = read_csv(py.dir / f"repeat-{k}" / "metrics.csv")
        b = read_csv(tmp_path / "cli" / f"repeat-{k}" / "metrics.csv")
        assert a and a == b
        assert (py.dir / f"repeat-{k}" / "population.json").read_text() == \
            (tmp_path / "cli" / f"repeat-{k}" / "population.json").read_text()
    # the returned metrics are the files' contents
    data, cols = frame_rows(py.metrics)
    assert len(data["trial"]) == 4
    first = read_csv(py.dir / "repeat-0" / "metrics.csv")
    for i, row in enumerate(first):
        for c in cols:
            want = float(row[c]) if row[c] != "" else np.nan
            np.testing.assert_equal(float(data[c][i]), want)


def test_engine_run_equals_cli_repeat(tmp_path, stcs_bin):
    cfg = stcs.config("smoke", repeats=2, trials=50)
    subprocess.run(
        [stcs_bin, "run", "smoke", "--repeats", "2", "--trials", "50", "--out", str(tmp_path / "cli"), "--quiet"],
        check=True, capture_output=True,
    )
    want = read_csv(tmp_path / "cli" / "repeat-1" / "metrics.csv")
    e = stcs.Engine(cfg, repeat=1)
    data, cols = frame_rows(e.run())
    got = [{c: data[c][i] for c in cols} for i in range(len(data["trial"]))]
    assert len(got) == len(want)
    for g, w in zip(got, want):
        for c in cols:
            exp = float(w[c]) if w[c] != "" else np.nan
            np.testing.assert_equal(float(g[c]), exp)


def test_load_cli_snapshot_continues_as_cli(tmp_path, stcs_bin):
    out = tmp_path / "cli"
    subprocess.run(
        [stcs_bin, "run", "smoke", "--repeats", "1", "--out", str(out), "--quiet"],
        check=True, capture_output=True,
    )
    e = stcs.Engine.load(out / "repeat-0" / "snapshot-50.json")
    assert e.trials_done == 50
    data, cols = frame_rows(e.run())
    want = read_csv(out / "repeat-0" / "metrics.csv")[2:]  # rows after trial 50 (interval 25)
    assert [int(t) for t in data["trial"]] == [int(w["trial"]) for w in want]
    for i, w in enumerate(want):
        for c in cols:
            exp = float(w[c]) if w[c] != "" else np.nan
            np.testing.assert_equal(float(data[c][i]), exp)


def test_cli_resumes_a_python_checkpoint(tmp_path, stcs_bin):
    """A checkpoint written by Engine.save is one `stcs resume` reads."""
    cfg = stcs.config("smoke", repeats=1)
    ref = stcs.run(cfg, out=tmp_path / "ref", threads=1)
    run = tmp_path / "run"
    (run / "repeat-0").mkdir(parents=True)
    (run / "config.toml").write_text(cfg.to_toml())
    e = stcs.Engine(cfg)
    e.run(50)
    e.save(run / "repeat-0" / "checkpoint.json")
    subprocess.run([stcs_bin, "resume", str(run), "--quiet"], check=True, capture_output=True)
    assert read_csv(run / "repeat-0" / "metrics.csv") == read_csv(ref.dir / "repeat-0" / "metrics.csv")
