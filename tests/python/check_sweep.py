"""Check a study that `lift sweep` ran: load it with Optuna and compare each trial with its run.

usage: check_sweep.py STORAGE_FILE STUDY OUT_DIR COMPLETE FAILED

The journal-file study must hold COMPLETE completed and FAILED failed trials; each completed
trial's value must equal the final evaluation return of its run (OUT_DIR/trial-N/eval.json),
and its parameters the values in OUT_DIR/trial-N.toml. Prints one JSON line.
"""
import json
import sys
import tomllib

import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend


def main() -> int:
    storage_file, study_name, out, n_complete, n_failed = sys.argv[1:6]
    storage = JournalStorage(JournalFileBackend(storage_file))
    study = optuna.load_study(study_name=study_name, storage=storage)
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == optuna.trial.TrialState.COMPLETE]
    failed = [t for t in trials if t.state == optuna.trial.TrialState.FAIL]
    errors = []
    for t in complete:
        final = json.load(open(f"{out}/trial-{t.number}/eval.json"))["eval"]["mean_return"]
        if abs(final - t.value) > 1e-9 * max(1.0, abs(t.value)):
            errors.append(f"trial {t.number}: value {t.value}, final evaluation {final}")
        cfg = tomllib.load(open(f"{out}/trial-{t.number}.toml", "rb"))
        for name, v in t.params.items():
            node = cfg
            for k in name.split("."):
                node = node[k]
            if node != v:
                errors.append(f"trial {t.number}: {name} = {v} asked, {node} in its override file")
    report = {"complete": len(complete), "failed": len(failed), "direction": study.direction.name,
              "values": [t.value for t in complete], "errors": errors}
    print(json.dumps(report))
    return 0 if not errors and len(complete) == int(n_complete) and len(failed) == int(n_failed) else 1


if __name__ == "__main__":
    sys.exit(main())
