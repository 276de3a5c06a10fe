#!/usr/bin/env bash
# The main job: a short pretraining of the default task (t1-lowdim-joystick) on whatever adapter
# is present, its evaluation, its curves (lift plot), a rendered rollout of the policy
# (lift render) and the exported policy (lift export), all in one run directory whose path is
# printed last. A few minutes on a 2-core CPU (128-wide networks, 64 envs, 48 k env steps, 2 updates per step); on a GPU
# the paper's preset at 1,024 envs for 2 M env steps. Override with STEPS=… OUT=… TASK=….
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
  # The CPU preset (docs/rl.md): networks and batch a 2-core machine updates in a few minutes.
  STEPS="${STEPS:-48000}"
  cfg="$(mktemp)"
  cat > "$cfg" <<'TOML'
envs = 64
[train]
updates_per_step = 2
min_fill = 1024
replay_capacity = 100000
[train.sac]
actor_hidden = [128, 128]
critic_hidden = [128, 128]
batch = 256
TOML
  $lift pretrain --task "$TASK" --steps "$STEPS" --config "$cfg" --eval-every 50 --eval-envs 64 --out "$OUT"
  rm -f "$cfg"
else
  STEPS="${STEPS:-2000000}"
  $lift pretrain --task "$TASK" --steps "$STEPS" --eval-every 100 --out "$OUT"
fi
$lift plot --run "$OUT" --out "$OUT/plots" > /dev/null
$lift render --run "$OUT" --steps 150 --every 3 --contacts --out "$OUT/rollout.gif" > /dev/null
$lift export --run "$OUT" --out "$OUT/policy.onnx"
echo "run: $OUT (metrics.jsonl, TensorBoard events, eval.json, plots/, rollout.gif, policy.onnx)"
echo "$OUT"
