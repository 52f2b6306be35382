"""Ctrl-C (SIGINT) stops a run cleanly: checkpoints written, KeyboardInterrupt
raised; resuming gives the metrics of an uninterrupted run."""

import csv
import os
import signal
import subprocess
import sys
import textwrap
import time

import stcs

CFG = {"repeats": 2, "trials": 2000, "metrics_interval": 25}

# Python installs this SIGINT handler at startup unless SIGINT is ignored,
# as it is in a job that a non-interactive shell starts in the background
# (`bash -c '... &'`, nohup, some CI runners). Each child script installs it
# itself, so that these tests do not depend on how the suite was launched.
HANDLER = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"


def rows(path):
    with open(path) as f:
        out = list(csv.DictReader(f))
    for r in out:
        del r["elapsed_s"]
    return out


def test_sigint_stops_run_and_resume_continues(tmp_path):
    out = tmp_path / "run"
    script = HANDLER + textwrap.dedent(
        f"""
        import stcs
        try:
            stcs.run(stcs.config("smoke", {CFG!r}), out={str(out)!r}, threads=2)
        except KeyboardInterrupt as e:
            print("interrupted:", e)
            raise SystemExit(3)
        print("finished")
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # wait until the first checkpoint exists (the run is under way), then Ctrl-C
    deadline = time.monotonic() + 120
    ckpt = out / "repeat-0" / "checkpoint.json"
    while not ckpt.exists() and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.kill(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 3, (stdout, stderr)
    assert "before the end; checkpoints are written" in stdout
    for k in range(2):
        assert (out / f"repeat-{k}" / "checkpoint.json").exists()
    done = stcs.resume(out)
    ref = stcs.run(stcs.config("smoke", CFG), out=tmp_path / "ref")
    for k in range(2):
        assert rows(done.dir / f"repeat-{k}" / "metrics.csv") == rows(ref.dir / f"repeat-{k}" / "metrics.csv")


def test_sigint_stops_engine_run_between_trials():
    script = HANDLER + textwrap.dedent(
        """
        import os, signal, threading, stcs
        e = stcs.Engine(stcs.config("smoke", trials=100000, metrics_interval=25))
        e.run(25)
        threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        try:
            e.run()
        except KeyboardInterrupt as err:
            n = e.trials_done
            assert 25 < n < 100000, n
            e.run(25 - n % 25)  # still usable: continue to the next row
            print("interrupted", n, e.trials_done)
        """
    )
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("interrupted")
