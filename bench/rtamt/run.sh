#!/usr/bin/env bash
# Times RTAMT's discrete-time offline monitor (PyPI `rtamt`, pure Python) next to
# `clarify stl robustness` on the 20,000-sample chirp and the four benchmark formulas, and
# prints samples/s and the ratio per formula. RTAMT lives in a throw-away venv.
#
#   bench/rtamt/run.sh [--until-samples N] [--repeats R]
#
# Needs python3 (with venv) and network access to PyPI; builds the release binary if needed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "building clarify (release)..." >&2
(cd "$root" && cargo build --release -q -p clarify)
target="${CARGO_TARGET_DIR:-$root/target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
bin="$target/release/clarify"

echo "installing rtamt into a throw-away venv..." >&2
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q --disable-pip-version-check rtamt >&2

"$work/venv/bin/python" "$here/compare.py" --clarify "$bin" --work "$work" "$@"
