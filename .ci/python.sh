#!/usr/bin/env bash
# The Python package (crates/stcs-py): build its wheel with maturin in a fresh
# virtual environment, install it there and run its pytest suite. Exits
# non-zero on any failure, and when pytest collects no test (exit 5).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
venv=$(mktemp -d "${TMPDIR:-/tmp}/stcs-py.XXXXXX")
trap 'rm -rf "$venv"' EXIT

echo "== Python package (crates/stcs-py): fresh venv in $venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check maturin numpy gymnasium pytest
# pandas is optional: without it metrics come as dicts of numpy arrays.
"$venv/bin/pip" install -q --disable-pip-version-check pandas ||
  echo "pandas could not be installed: the tests run without it"

echo "== maturin build (abi3 wheel)"
CARGO_TARGET_DIR="$root/target" "$venv/bin/maturin" build --release --quiet \
  -m crates/stcs-py/Cargo.toml -o "$venv/wheels"
"$venv/bin/pip" install -q --disable-pip-version-check "$venv"/wheels/stcs-*.whl

# The binary the Python == CLI tests compare with (built by the cargo tests).
cargo build --release -q -p stcs-cli
export STCS_BIN="$root/target/release/stcs"

echo "== pytest"
cd "$venv" # import the installed wheel, not the source tree
set +e
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/crates/stcs-py/tests"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "pytest collected no tests" >&2
  exit 1
fi
exit "$rc"
