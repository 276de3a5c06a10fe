#!/usr/bin/env bash
# The test command: installs the software adapter if needed, then runs every test in release mode.
# Tests that need an adapter fail (not skip) when LIFT_REQUIRE_ADAPTER=1 (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
# Mesa prints a warning per adapter probe without a runtime dir on headless machines.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/lift-xdg-$(id -u)"; mkdir -p -m 700 "$XDG_RUNTIME_DIR"; fi
bash scripts/setup.sh
# ONNX Runtime, TensorBoard and Optuna for the tests that check lift's exports with them.
bash scripts/setup_python.sh
export LIFT_PYTHON="${LIFT_PYTHON:-$PWD/.venv/bin/python}"
# `cargo test` also builds target/release/lift; build once, show the adapter, then test.
cargo test --release --locked --no-run
./target/release/lift info
# The library's unit tests run one at a time: several draw from burn's process-global random
# generator, and the checkpoint test re-seeds it to replay an update exactly, so a concurrent
# draw makes it fail now and then. They take well under a second.
cargo test --release --locked --lib -- --test-threads 1 "$@"
cargo test --release --locked --bins --test integration -- --test-threads 2 "$@"
