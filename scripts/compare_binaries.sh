#!/usr/bin/env bash
# Behaviour check of a refactoring: run the same task rollouts (random actions, noise, pushes and
# randomization as each task's preset has them) with two lift binaries and compare the JSONL
# outputs byte for byte (every observation entry, reward term, reward and done flag of the
# recorded envs, plus the summary). Usage: scripts/compare_binaries.sh OLD_LIFT NEW_LIFT [STEPS]
set -euo pipefail
old=$1; new=$2; steps=${3:-200}
dir=$(mktemp -d)
status=0
for task in t1-lowdim-joystick t1-lowdim-joystick-rough t1-lowdim-sim-finetune t1-lowdim-sim-finetune-rough \
            t1-joystick t1-joystick-rough g1-joystick g1-joystick-rough; do
  for bin in old new; do
    "${!bin}" env rollout "$task" --envs 64 --steps "$steps" --policy random --seed 7 \
      --record 0,5,17,63 --out "$dir/$task.$bin.jsonl" >/dev/null
  done
  if cmp -s "$dir/$task.old.jsonl" "$dir/$task.new.jsonl"; then
    echo "$task: identical ($(wc -l < "$dir/$task.new.jsonl") lines)"
  else
    echo "$task: DIFFERENT"; status=1
  fi
done
rm -rf "$dir"
exit $status
