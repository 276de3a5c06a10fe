#!/usr/bin/env bash
# The long form of the kill test (docs/reliability.md, "Kill test"): `lift pretrain` (transition
# log, a checkpoint every 5 steps), `lift wm train` and `lift finetune` are each killed with SIGKILL
# KILLS times (default 20) at moments drawn from SEED, resumed each time, and checked after every
# kill (tests/integration/kill.rs says what). CI runs the same tests with 3 kills.
#   bash scripts/kill_test.sh [KILLS] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/lift-xdg-$(id -u)"; mkdir -p -m 700 "$XDG_RUNTIME_DIR"; fi
export LIFT_KILLS="${1:-20}" LIFT_KILL_SEED="${2:-15}" LIFT_REQUIRE_ADAPTER=1 LIFT_ADAPTER="${LIFT_ADAPTER:-cpu}"
start=$(date +%s)
cargo test --release --locked --test integration kill:: -- --test-threads 1 --nocapture 2>&1 \
  | grep -E "^(pretrain|wm train|finetune):|^test |test result|panicked|assert" 
echo "kill test: $LIFT_KILLS kills per command, seed $LIFT_KILL_SEED, $(( $(date +%s) - start )) s"
