#!/usr/bin/env bash
# The benchmarks: show the adapter, then measure the simulator and the T1 12-DoF task at 1,024
# envs (JSON on stdout). docs/PERF.md has the rest (`lift bench …`).
set -euo pipefail
cd "$(dirname "$0")/.."
# Mesa prints a warning per adapter probe without a runtime dir on headless machines.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/lift-xdg-$(id -u)"; mkdir -p -m 700 "$XDG_RUNTIME_DIR"; fi
bash scripts/setup.sh
cargo build --release --locked --bin lift
./target/release/lift info
./target/release/lift bench sim t1_12dof --envs 1024
./target/release/lift bench env t1-lowdim-joystick --envs 1024
