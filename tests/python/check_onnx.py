"""Check an ONNX policy exported by `lift export` with an independent runtime.

usage: check_onnx.py MODEL.onnx CASES.json

CASES.json holds {"obs": [[...], ...], "action": [[...], ...]}: observation rows and the actions
burn's actor gave for them. The model must pass onnx's checker, run in ONNX Runtime, and agree
with burn to 1e-5 (max abs difference). Prints one JSON line with the result and the metadata.
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort


def main() -> int:
    model_path, cases_path = sys.argv[1], sys.argv[2]
    model = onnx.load(model_path)
    onnx.checker.check_model(model, full_check=True)
    cases = json.load(open(cases_path))
    obs = np.asarray(cases["obs"], dtype=np.float32)
    want = np.asarray(cases["action"], dtype=np.float32)
    sess = ort.InferenceSession(model_path, providers=["CPUExecutionProvider"])
    inputs = [i.name for i in sess.get_inputs()]
    outputs = [o.name for o in sess.get_outputs()]
    (got,) = sess.run(["action"], {"obs": obs})
    diff = float(np.max(np.abs(got - want)))
    meta = sess.get_modelmeta().custom_metadata_map
    result = {
        "inputs": inputs,
        "outputs": outputs,
        "rows": int(obs.shape[0]),
        "max_abs_diff": diff,
        "metadata_keys": sorted(meta),
        "task": meta.get("task"),
    }
    print(json.dumps(result))
    if diff > 1e-5 or inputs != ["obs"] or outputs != ["action"]:
        print(f"mismatch: max |onnxruntime - burn| = {diff}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
