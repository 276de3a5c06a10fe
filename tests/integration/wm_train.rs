//! `lift wm train|eval|predict` end to end on a CI-sized transition log of `t1-lowdim-sim-finetune`
//! written by `lift pretrain --log-transitions` (docs/wm.md, "Shown"): training lowers the held-out
//! NLL and the 4-step error of both the physics-informed model and the ensemble; `eval` writes its
//! JSON and an SVG figure; `--resume` continues a run; a mangled log is an error naming the file
//! and the field; non-finite rows are skipped and counted.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::support::{last_json, lift, metrics, run, run_ok};

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("wm", name)
}

/// 64 envs × 100 steps of uniformly random actions (no SAC update: `min_fill` above the run),
/// logged. Written once per test binary.
pub(crate) fn log_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        crate::support::ctx().expect("adapter");
        let dir = scratch("log");
        let cfg = dir.join("collect.toml");
        std::fs::write(
            &cfg,
            "envs = 64\n[train]\nmin_fill = 1000000\nreplay_capacity = 8192\n\
             [train.sac]\nactor_hidden = [16]\ncritic_hidden = [16]\nbatch = 16\n",
        )
        .unwrap();
        let log = dir.join("transitions");
        run_ok(
            lift()
                .args([
                    "pretrain",
                    "--task",
                    "t1-lowdim-sim-finetune",
                    "--steps",
                    "6400",
                    "--eval-every",
                    "0",
                    "--eval-envs",
                    "4",
                ])
                .args([
                    "--config".as_ref(),
                    cfg.as_os_str(),
                    "--out".as_ref(),
                    dir.join("collect").as_os_str(),
                    "--log-transitions".as_ref(),
                    log.as_os_str(),
                ]),
        );
        log
    })
}

/// Small networks and few epochs for CI.
fn small_config(dir: &Path, epochs: usize, extra: &str) -> PathBuf {
    let p = dir.join("wm.toml");
    std::fs::write(
        &p,
        format!("[wm]\nhidden = [64, 64]\nl2 = [2.5e-5, 5e-5, 1e-4]\nmax_epochs = {epochs}\npatience = 6\nscale_rows = 2000\n{extra}"),
    )
    .unwrap();
    p
}

/// `lift wm train --data LOG --out RUN --config CFG` with `flags`; its stdout.
fn wm_train(log: &Path, run_dir: &Path, cfg: &Path, flags: &[&str]) -> String {
    run_ok(lift().args(["wm", "train"]).args(flags).args([
        "--data".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        run_dir.as_os_str(),
        "--config".as_ref(),
        cfg.as_os_str(),
    ]))
}

fn train_and_check(model: &str, extra: &str) -> PathBuf {
    let log = log_dir();
    let dir = scratch(&format!("train-{model}"));
    let cfg = small_config(&dir, 6, extra);
    let run_dir = dir.join("run");
    let out = wm_train(log, &run_dir, &cfg, &["--model", model, "--horizon", "4"]);
    let summary = last_json(&out);
    let m = metrics(&run_dir);
    assert_eq!(m[0]["epoch"], 0, "the untrained model is evaluated first");
    let first = &m[0];
    let last = m.last().unwrap();
    let mean = |v: &serde_json::Value| {
        let a = v.as_array().unwrap();
        a.iter().map(|x| x.as_f64().unwrap()).sum::<f64>() / a.len() as f64
    };
    let (nll0, nll1) = (first["holdout_nll"].as_f64().unwrap(), last["holdout_nll"].as_f64().unwrap());
    let (e0, e1) =
        (first["holdout_mse_steps"][3].as_f64().unwrap(), last["holdout_mse_steps"][3].as_f64().unwrap());
    assert!(nll1 < nll0 - 0.5, "{model}: held-out NLL {nll0} → {nll1}");
    assert!(e1 < 0.7 * e0, "{model}: held-out 4-step MSE {e0} → {e1}");
    assert!(mean(&last["holdout_mse"]) < mean(&first["holdout_mse"]));
    assert!(summary["summary"]["holdout_windows"].as_u64().unwrap() >= 1000);
    assert_eq!(summary["summary"]["nonfinite_rows"], 0);
    run_dir
}

#[test]
fn physics_model_training_lowers_heldout_nll_and_four_step_error_and_eval_predict_read_it() {
    let run_dir = train_and_check("physics", "");
    let log = log_dir();
    // Open-loop errors per group at the requested horizons, with the known physics alone beside.
    let json = run_dir.join("eval.json");
    let out = run_ok(lift().args(["wm", "eval", "--horizons", "1,4", "--max-windows", "200"]).args([
        "--run".as_ref(),
        run_dir.as_os_str(),
        "--data".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        json.as_os_str(),
    ]));
    let e = last_json(&out);
    assert_eq!(
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&json).unwrap()).unwrap(),
        e
    );
    let svg = std::fs::read_to_string(run_dir.join("eval.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("joint_velocities") && svg.contains("known physics alone")
    );
    // `lift plot` knows a world-model run: NLL and MSE curves, the error against the horizon.
    let plots = run_dir.join("plots");
    let written = last_json(&run_ok(lift().args(["plot", "--run"]).arg(&run_dir).arg("--out").arg(&plots)));
    let names: Vec<&str> =
        written.as_array().unwrap().iter().map(|w| w["figure"].as_str().unwrap()).collect();
    assert_eq!(names, ["nll", "holdout_mse", "error_vs_horizon"]);
    // The same log twice: every window stays inside one log, so the errors are the same.
    let mut twice = log.as_os_str().to_owned();
    twice.push(",");
    twice.push(log.as_os_str());
    let eval_all = |data: &std::ffi::OsStr| {
        last_json(&run_ok(
            lift().args(["wm", "eval", "--horizons", "1,4", "--max-windows", "100000"]).args([
                "--run".as_ref(),
                run_dir.as_os_str(),
                "--data".as_ref(),
                data,
            ]),
        ))
    };
    let (one, two) = (eval_all(log.as_os_str()), eval_all(&twice));
    assert_eq!(two["windows"].as_u64().unwrap(), 2 * one["windows"].as_u64().unwrap());
    for (a, b) in one["horizons"].as_array().unwrap().iter().zip(two["horizons"].as_array().unwrap()) {
        let (a, b) = (a["mse_normalized"].as_f64().unwrap(), b["mse_normalized"].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "{a} vs {b}");
    }
    let h = e["horizons"].as_array().unwrap();
    assert_eq!(h.len(), 2);
    for g in [
        "gravity",
        "angular_velocity",
        "joint_positions",
        "joint_velocities",
        "base_velocity",
        "height",
        "quaternion",
    ] {
        let (e1, e4) = (h[0]["groups"][g].as_f64().unwrap(), h[1]["groups"][g].as_f64().unwrap());
        assert!(e1.is_finite() && e4.is_finite() && e1 >= 0.0, "{g}: {e1} {e4}");
    }
    assert!(
        h[1]["mse_normalized"].as_f64().unwrap() > h[0]["mse_normalized"].as_f64().unwrap(),
        "error grows with the horizon"
    );
    assert!(e["physics_only"].is_array() && e["nll"].as_f64().unwrap().is_finite());
    // Predict: the model's next state, and with --physics-only the known physics alone.
    let t = lift::wm::data::open_log(log, "t1-lowdim-sim-finetune", 57, 12).unwrap().read_chunk(0).unwrap();
    let items = serde_json::json!([{ "state": t.state_row(0), "action": t.action_row(0) }]);
    let f = run_dir.join("states.json");
    std::fs::write(&f, items.to_string()).unwrap();
    let p: serde_json::Value = serde_json::from_str(&run_ok(lift().args(["wm", "predict"]).args([
        "--run".as_ref(),
        run_dir.as_os_str(),
        "--states".as_ref(),
        f.as_os_str(),
    ])))
    .unwrap();
    let q: serde_json::Value =
        serde_json::from_str(&run_ok(lift().args(["wm", "predict", "--physics-only"]).args([
            "--run".as_ref(),
            run_dir.as_os_str(),
            "--states".as_ref(),
            f.as_os_str(),
        ])))
        .unwrap();
    let (a, b) = (p[0]["next_state"].as_array().unwrap(), q[0]["next_state"].as_array().unwrap());
    assert_eq!(a.len(), 57);
    assert!(
        a.iter().zip(b).any(|(x, y)| (x.as_f64().unwrap() - y.as_f64().unwrap()).abs() > 1e-4),
        "the residual acts"
    );
    // --resume continues the run from its checkpoint to the new --max-epochs in all: epochs 7
    // and 8 in the same metrics file, numbered on from the run's 6.
    let before = metrics(&run_dir).len();
    let out = run_ok(lift().args(["wm", "train", "--max-epochs", "8"]).args([
        "--data".as_ref(),
        log.as_os_str(),
        "--resume".as_ref(),
        run_dir.as_os_str(),
    ]));
    assert_eq!(last_json(&out)["summary"]["epochs"], 8);
    let m = metrics(&run_dir);
    assert_eq!(m.len(), before + 2, "epochs 7 and 8");
    assert!(m.iter().enumerate().all(|(i, r)| r["epoch"] == i), "epochs run 0, 1, … once");
    // A fresh run never overwrites an existing one.
    let (ok, _, err) = run(lift().args(["wm", "train"]).args([
        "--data".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        run_dir.as_os_str(),
    ]));
    assert!(!ok && err.contains("--out") && err.contains("config.json"), "{err}");
}

#[test]
fn ensemble_training_lowers_heldout_nll_and_four_step_error() {
    train_and_check("ensemble", "members = 3\nelites = 2\n");
}

/// A copy of the log with `edit` applied to it.
fn mangled(name: &str, edit: impl FnOnce(&Path)) -> PathBuf {
    let src = log_dir();
    let dst = scratch(&format!("mangled-{name}"));
    let copy = |from: &Path, to: &Path| {
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                std::fs::create_dir_all(to.join(e.file_name())).unwrap();
                for f in std::fs::read_dir(e.path()).unwrap() {
                    let f = f.unwrap();
                    std::fs::copy(f.path(), to.join(e.file_name()).join(f.file_name())).unwrap();
                }
            } else {
                std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
            }
        }
    };
    copy(src, &dst);
    edit(&dst);
    dst
}

fn train_err(log: &Path, name: &str) -> String {
    let dir = scratch(&format!("err-{name}"));
    let (ok, _, err) = run(lift().args(["wm", "train"]).args([
        "--data".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        dir.join("run").as_os_str(),
    ]));
    assert!(!ok, "{name}: training on a mangled log must fail");
    err
}

fn edit_manifest(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let p = dir.join("manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    f(&mut m);
    std::fs::write(&p, m.to_string()).unwrap();
}

#[test]
fn mangled_logs_are_errors_naming_file_and_field_and_nonfinite_rows_are_counted() {
    let wrong_task = mangled("task", |d| {
        edit_manifest(d, |m| {
            m["meta"]["task"] = "t1-lowdim-joystick".into();
        })
    });
    let e = train_err(&wrong_task, "task");
    assert!(e.contains("manifest.json") && e.contains("meta.task"), "{e}");
    // Logs of two tasks in one corpus.
    let dir = scratch("err-mixed");
    let mut both = log_dir().as_os_str().to_owned();
    both.push(",");
    both.push(wrong_task.as_os_str());
    let (ok, _, e) = run(lift().args(["wm", "train"]).args([
        "--data".as_ref(),
        both.as_os_str(),
        "--out".as_ref(),
        dir.join("run").as_os_str(),
    ]));
    assert!(
        !ok && e.contains("--data") && e.contains("meta.task") && e.contains("t1-lowdim-joystick"),
        "{e}"
    );

    let wrong_dims = mangled("dims", |d| {
        edit_manifest(d, |m| {
            for f in m["fields"].as_array_mut().unwrap() {
                if f["name"] == "action" {
                    f["dim"] = 11.into();
                }
            }
        })
    });
    let e = train_err(&wrong_dims, "dims");
    assert!(e.contains("manifest.json") && e.contains("`action`") && e.contains("11"), "{e}");

    let missing = mangled("missing", |d| {
        edit_manifest(d, |m| {
            m["fields"].as_array_mut().unwrap().retain(|f| f["name"] != "next_wm_state");
        })
    });
    let e = train_err(&missing, "missing");
    assert!(e.contains("manifest.json") && e.contains("next_wm_state"), "{e}");

    let truncated = mangled("truncated", |d| {
        let chunk = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()).find(|p| p.is_dir()).unwrap();
        let f = chunk.join("action.npy");
        let bytes = std::fs::read(&f).unwrap();
        std::fs::write(&f, &bytes[..bytes.len() - 100]).unwrap();
    });
    let e = train_err(&truncated, "truncated");
    assert!(e.contains("action.npy"), "{e}");

    // NaN in 7 rows' states: skipped and counted, and the model still trains to finite losses.
    let nan = mangled("nan", |d| {
        let chunk = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()).find(|p| p.is_dir()).unwrap();
        let f = chunk.join("wm_state.npy");
        let mut bytes = std::fs::read(&f).unwrap();
        let header = bytes.len() - 6400 * 57 * 4;
        for r in [3usize, 100, 101, 2000, 4000, 5000, 6399] {
            let at = header + (r * 57 + 5) * 4;
            bytes[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        }
        std::fs::write(&f, bytes).unwrap();
    });
    let dir = scratch("nan-run");
    let cfg = small_config(&dir, 1, "");
    let out = wm_train(&nan, &dir.join("run"), &cfg, &[]);
    let s = last_json(&out);
    assert_eq!(s["summary"]["nonfinite_rows"], 7);
    let m = metrics(&dir.join("run"));
    assert!(m.iter().all(|r| r["holdout_nll"].as_f64().is_some_and(f64::is_finite)));
}

/// The same training on burn's wgpu backend (the physics step's WGSL kernels on the simulator's
/// device; lavapipe here): one epoch of a small model lowers the held-out NLL and MSE.
#[test]
fn training_on_the_wgpu_backend_lowers_the_heldout_nll() {
    let log = log_dir();
    let dir = scratch("wgpu");
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, "[wm]\nhidden = [32]\nl2 = [5e-5, 5e-5]\nmax_epochs = 1\nscale_rows = 500\n")
        .unwrap();
    let run_dir = dir.join("run");
    let out = wm_train(log, &run_dir, &cfg, &["--backend", "wgpu"]);
    assert_eq!(last_json(&out)["summary"]["epochs"], 1);
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["backend"], "wgpu");
    let m = metrics(&run_dir);
    let nll = |r: &serde_json::Value| r["holdout_nll"].as_f64().unwrap();
    let mse = |r: &serde_json::Value| r["holdout_mse"][0].as_f64().unwrap();
    assert!(nll(&m[1]) < nll(&m[0]) && mse(&m[1]) < mse(&m[0]), "{:?}", m);
}
