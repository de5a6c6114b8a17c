#!/usr/bin/env bash
# Builds the Python package (python/: pyo3 + maturin) into its own venv and runs its tests:
#   scripts/python_test.sh
# The venv lives in python/.venv (override with MPDT_PY_VENV); the extension is built in release
# mode into python/target. The dataset test runs the mpdt CLI that `cargo test` or `cargo build`
# left in target/ (or $MPDT_BIN).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${MPDT_PY_VENV:-$root/python/.venv}
[[ -x "$venv/bin/python" ]] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.16,<2" "gymnasium>=1.0" numpy pytest "minari[hdf5]" pillow
cd "$root/python"
VIRTUAL_ENV=$venv PATH="$venv/bin:$PATH" CARGO_TARGET_DIR="$root/python/target" \
    "$venv/bin/maturin" develop --release --quiet
"$venv/bin/python" -m pytest -q tests
