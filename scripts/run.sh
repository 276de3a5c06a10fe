#!/usr/bin/env bash
# The main job: a short pretraining of the default task (t1-lowdim-joystick) on whatever adapter
# is present, its evaluation, its curves (lift plot), a rendered rollout of the policy
# (lift render) and the exported policy (lift export), all in one run directory whose path is
# printed last; then the same for the walking policy shipped in assets/policies/ (evaluated on
# 256 envs under the task's random commands and at a fixed 1.0 m/s, rendered walking, exported).
# On a CPU adapter the walking recipe (`--preset cpu-walk-mirror`: 256 envs, 256-256 networks, 4
# updates per step, 3-step returns, layer-normalized critics, mirror augmentation) for 2.56 M env
# steps, 7-12 minutes on 2 cores, by which its deterministic episodes last several times the zero
# policy's 56 steps (docs/PERF.md); on a GPU the paper's preset at 1,000 envs for 2 M env steps.
# Override with STEPS=… OUT=… TASK=… PRESET=… (CPU only; PRESET=cpu-walk for a task without a
# left–right mirror).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/lift-xdg-$(id -u)"; mkdir -p -m 700 "$XDG_RUNTIME_DIR"; fi
bash scripts/setup.sh
cargo build --release --locked --bin lift
lift=./target/release/lift
$lift info
TASK="${TASK:-t1-lowdim-joystick}"
OUT="${OUT:-runs/main-$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$(dirname "$OUT")"
if $lift info --json | grep -q '"software": *true'; then
  STEPS="${STEPS:-2560000}"
  $lift pretrain --task "$TASK" --preset "${PRESET:-cpu-walk-mirror}" --steps "$STEPS" --eval-every 2000 --eval-envs 64 \
    --eval-speed 1.0 --out "$OUT"
else
  STEPS="${STEPS:-2000000}"
  $lift pretrain --task "$TASK" --steps "$STEPS" --eval-every 100 --out "$OUT"
fi
$lift plot --run "$OUT" --out "$OUT/plots" > /dev/null
$lift render --run "$OUT" --steps 150 --every 3 --contacts --out "$OUT/rollout.gif" > /dev/null
$lift export --run "$OUT" --out "$OUT/policy.onnx"
echo "run: $OUT (metrics.jsonl, TensorBoard events, eval.json, plots/, rollout.gif, policy.onnx)"
SHIPPED=assets/policies/t1-lowdim-joystick-cpu-walk-mirror-s0
if [ "$TASK" = t1-lowdim-joystick ] && [ -d "$SHIPPED" ]; then
  mkdir -p "$OUT/shipped"
  $lift eval --run "$SHIPPED" --envs 256 --seed 1000 > "$OUT/shipped/eval.json"
  $lift eval --run "$SHIPPED" --envs 256 --seed 1000 --speed 1.0 > "$OUT/shipped/eval-1.0.json"
  $lift render --run "$SHIPPED" --speed 1.0 --steps 300 --every 3 --contacts --out "$OUT/shipped/walk.gif" > /dev/null
  $lift export --run "$SHIPPED" --out "$OUT/shipped/policy.onnx"
  echo "shipped walking policy $SHIPPED: $OUT/shipped (eval.json, eval-1.0.json, walk.gif, policy.onnx;"
  echo "  its own evaluation at training time: $SHIPPED/eval.json)"
fi
echo "$OUT"
