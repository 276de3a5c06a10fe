"""Read a run's TensorBoard event files with TensorBoard's own loader and compare them with
the run's metrics.jsonl.

usage: check_tensorboard.py RUN_DIR STEP_KEY TAG [TAG ...]

For each TAG (a metrics.jsonl field path such as losses/critic), the scalars TensorBoard keeps
(after its purge of the steps a resumed run rolled back) must equal, step for step, the
values in metrics.jsonl at the records' STEP_KEY, to f32 precision. Prints one JSON line.
"""
import json
import math
import sys

from tensorboard.backend.event_processing import event_accumulator


def field(record, path):
    v = record
    for k in path.split("/"):
        if not isinstance(v, dict) or k not in v:
            return None
        v = v[k]
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def main() -> int:
    run, step_key, tags = sys.argv[1], sys.argv[2], sys.argv[3:]
    acc = event_accumulator.EventAccumulator(run, size_guidance={event_accumulator.SCALARS: 0})
    acc.Reload()
    have = acc.Tags()["scalars"]
    records = []
    for line in open(f"{run}/metrics.jsonl"):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass
    report = {"tags": {}, "all_tags": len(have)}
    ok = True
    for tag in tags:
        want = [(r[step_key], field(r, tag)) for r in records if field(r, tag) is not None]
        want = [(s, v) for s, v in want if math.isfinite(v)]
        got = [(e.step, e.value) for e in acc.Scalars(tag)] if tag in have else []
        same = len(got) == len(want) and all(
            gs == ws and abs(gv - wv) <= 1e-6 * max(1.0, abs(wv)) for (gs, gv), (ws, wv) in zip(got, want)
        )
        steps = [s for s, _ in got]
        report["tags"][tag] = {"points": len(got), "expected": len(want), "equal": same,
                               "increasing": all(a < b for a, b in zip(steps, steps[1:]))}
        ok = ok and same and len(got) > 0 and report["tags"][tag]["increasing"]
    print(json.dumps(report))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
