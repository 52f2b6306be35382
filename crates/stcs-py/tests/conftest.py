"""Shared fixtures: the `stcs` binary for the Python == CLI comparisons."""

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def stcs_bin():
    """The built `stcs` binary: $STCS_BIN (must exist when set), else
    target/release/stcs of the repository, else `stcs` on PATH."""
    env = os.environ.get("STCS_BIN")
    if env:
        assert Path(env).is_file(), f"STCS_BIN={env} does not exist"
        return env
    local = REPO / "target" / "release" / "stcs"
    if local.is_file():
        return str(local)
    found = shutil.which("stcs")
    if not found:
        pytest.skip("no stcs binary: build it with `cargo build --release -p stcs-cli` or set STCS_BIN")
    return found
