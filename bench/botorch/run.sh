#!/usr/bin/env bash
# Side-by-side GP fit benchmark: BoTorch SingleTaskGP vs clarify-bal on the same synthetic data.
# Makes a throw-away virtual environment (or reuses $BOTORCH_VENV), installs botorch from PyPI,
# and runs compare.py, which also runs `cargo run --release -p clarify-bal --example gp_compare`.
#   bench/botorch/run.sh [REPEATS]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="${BOTORCH_VENV:-$(mktemp -d)/venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --upgrade pip
  "$venv/bin/pip" install --quiet botorch
fi
"$venv/bin/python" "$here/compare.py" "${1:-3}"
