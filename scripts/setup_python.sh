#!/usr/bin/env bash
# The Python tools the tests check lift's output with (ONNX Runtime, TensorBoard's reader,
# Optuna) and the Optuna that `lift sweep` drives, in .venv at the repository root, from PyPI
# (tests/python/requirements.txt). Safe to run repeatedly: an up-to-date .venv is kept.
set -euo pipefail
cd "$(dirname "$0")/.."
req=tests/python/requirements.txt
stamp=.venv/.requirements
if [ -x .venv/bin/python ] && cmp -s "$req" "$stamp"; then
  exit 0
fi
command -v python3 >/dev/null || { echo "setup_python: python3 not found (apt-get install python3 python3-venv)" >&2; exit 1; }
python3 -m venv .venv
.venv/bin/pip install -q --disable-pip-version-check -r "$req"
cp "$req" "$stamp"
echo "setup_python: .venv ready ($(.venv/bin/python --version))" >&2
