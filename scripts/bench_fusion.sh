#!/usr/bin/env bash
# burn's fusion on the wgpu backend, side by side in one run (docs/PERF.md, "burn's fusion and
# autotune"): the SAC update (paper networks, batch 1,024, T1 rows) and the world model's
# training step (physics-informed 4 x 400, B = 200, H = 4; and the ensemble) on burn wgpu with
# the fusers off and on, and the CPU paths (flex with the fused host operations) that fusion must
# leave unchanged. Each bench is its own process (fusion is chosen per process). With
# LIFT_BEFORE=path/to/an/older/lift, that binary runs the same wgpu benches first (e.g. the build
# before fusion). JSON per bench and summary.json under $OUT (default bench_fusion/).
set -uo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-bench_fusion}"
LIFT="${LIFT:-./target/release/lift}"
SAC_UPDATES="${SAC_UPDATES:-3}"
WM_REPS="${WM_REPS:-3}"
mkdir -p "$OUT"
run() {
  local name=$1 bin=$2; shift 2
  local t0=$SECONDS
  if "$bin" "$@" > "$OUT/$name.json" 2> "$OUT/$name.err"; then
    echo "bench_fusion: $name ok ($((SECONDS - t0)) s)"
  else
    echo "bench_fusion: $name FAILED: $(tail -n 2 "$OUT/$name.err" | tr '\n' ' ')"
    echo null > "$OUT/$name.json"
  fi
}
SAC=(bench sac --backend wgpu --updates "$SAC_UPDATES" --warmup 2)
WM=(bench wm --backends wgpu --models physics --reps "$WM_REPS" --warmup 2)
ENS=(bench wm --backends wgpu --models ensemble --reps 1 --warmup 1)
NAMES=()
if [ -n "${LIFT_BEFORE:-}" ]; then
  run sac_before "$LIFT_BEFORE" "${SAC[@]}"
  run wm_before "$LIFT_BEFORE" "${WM[@]}"
  run ensemble_before "$LIFT_BEFORE" "${ENS[@]}"
  NAMES+=(sac_before wm_before ensemble_before)
fi
for f in off on; do
  run "sac_fusion_$f" "$LIFT" --fusion "$f" "${SAC[@]}"
  run "wm_fusion_$f" "$LIFT" --fusion "$f" "${WM[@]}"
  run "ensemble_fusion_$f" "$LIFT" --fusion "$f" "${ENS[@]}"
  NAMES+=("sac_fusion_$f" "wm_fusion_$f" "ensemble_fusion_$f")
done
run sac_flex "$LIFT" bench sac --backend flex --updates 20 --warmup 3
run wm_flex "$LIFT" bench wm --backends flex --models physics --reps 10 --warmup 2
NAMES+=(sac_flex wm_flex)
if [ -n "${LIFT_BEFORE:-}" ]; then
  run sac_flex_before "$LIFT_BEFORE" bench sac --backend flex --updates 20 --warmup 3
  run wm_flex_before "$LIFT_BEFORE" bench wm --backends flex --models physics --reps 10 --warmup 2
  NAMES+=(sac_flex_before wm_flex_before)
fi
{
  echo "{"
  n=${#NAMES[@]}; i=0
  for name in "${NAMES[@]}"; do
    i=$((i + 1)); sep=","; [ $i = "$n" ] && sep=""
    printf '  "%s": %s%s\n' "$name" "$(cat "$OUT/$name.json")" "$sep"
  done
  echo "}"
} > "$OUT/summary.json"
echo "bench_fusion: results in $OUT/summary.json"
