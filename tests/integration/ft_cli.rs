//! `lift finetune` through the binary on the pendulum (docs/finetune.md, "CLI"): a pretraining run
//! and a world model from its log, finetuning with metrics and a checkpoint per epoch, a killed run
//! resumed from its last epoch with every env transition kept, and bad inputs refused with one line
//! naming the culprit.

use std::path::Path;

use crate::support::{lift, metrics, run, run_ok, scratch};

pub(crate) const FT_CONFIG: &str = "[finetune]\nhupts_base = 2.0\nhupts_slope = 0.0\nhupts_max = 2\nrollout_starts = 32\n\
model_samples = 256\nreal_samples = 16\nupdates_per_block = 2\neval_envs = 4\n";
const WM_CONFIG: &str = "[wm]\nhidden = [32, 32]\nl2 = [2.5e-5, 5e-5, 1e-4]\nbatch = 64\nmax_epochs = 3\n";

/// A pendulum pretraining run with its transition log, and a world model trained on the log.
pub(crate) fn sources(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let (policy, log, wm) = (dir.join("policy"), dir.join("log"), dir.join("wm"));
    run_ok(lift().args(["pretrain", "--task", "pendulum", "--steps", "400", "--envs", "4"]).args([
        "--out".as_ref(),
        policy.as_os_str(),
        "--log-transitions".as_ref(),
        log.as_os_str(),
    ]));
    let cfg = dir.join("wm.toml");
    std::fs::write(&cfg, WM_CONFIG).unwrap();
    run_ok(lift().args(["wm", "train"]).args([
        "--data".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        wm.as_os_str(),
        "--config".as_ref(),
        cfg.as_os_str(),
    ]));
    (policy, wm)
}

pub(crate) fn finetune(
    policy: &Path,
    wm: &Path,
    out: &Path,
    cfg: &Path,
    epochs: &str,
) -> std::process::Command {
    finetune_to(policy, wm, out, cfg, epochs, Path::new("pendulum-damped"))
}

fn finetune_to(
    policy: &Path,
    wm: &Path,
    out: &Path,
    cfg: &Path,
    epochs: &str,
    target: &Path,
) -> std::process::Command {
    let mut c = lift();
    c.args(["finetune", "--epochs", epochs, "--target"]).arg(target).args([
        "--policy".as_ref(),
        policy.as_os_str(),
        "--wm".as_ref(),
        wm.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--config".as_ref(),
        cfg.as_os_str(),
    ]);
    c
}

fn state(out: &Path) -> serde_json::Value {
    try_state(out).expect("checkpoint/state.json")
}

/// The checkpoint record, or None while there is none (or it is being swapped in).
fn try_state(out: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(out.join("checkpoint/state.json")).ok()?).ok()
}

/// Complete lines of metrics.jsonl (a line being written is not counted).
fn complete_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("metrics.jsonl")).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn finetune_runs_checkpoints_every_epoch_and_a_killed_run_resumes_with_its_env_data() {
    if crate::gpu!().is_none() {
        return;
    }
    let dir = scratch("ft_cli", "resume");
    let (policy, wm) = sources(&dir);
    let cfg = dir.join("ft.toml");
    std::fs::write(&cfg, FT_CONFIG).unwrap();
    let out = dir.join("run");
    let stdout = run_ok(&mut finetune(&policy, &wm, &out, &cfg, "1"));
    let summary = crate::support::last_json(&stdout);
    assert_eq!(summary["epochs"], 1);
    let m = metrics(&out);
    assert_eq!(m.len(), 1);
    // Prefill (200) and one epoch (200) of target steps; 2 blocks × 32 starts × H(0) = 1 rows.
    assert_eq!(m[0]["env_steps"], 400);
    assert_eq!(m[0]["rollout"]["rows"], 64);
    for k in ["model_fit", "collect", "rollout", "update", "eval"] {
        assert!(m[0]["seconds"][k].as_f64().unwrap() >= 0.0, "{k}");
    }
    assert!(m[0]["eval"]["mean_return"].as_f64().unwrap().is_finite());
    assert_eq!(state(&out)["pushed"], 400);
    // The finetuned policy is read as a run of its own: `lift eval` in the target, with the
    // run's evaluation envs and seed, reproduces the epoch's evaluation.
    let e = crate::support::last_json(&run_ok(
        lift().args(["eval", "--envs", "4", "--seed", "7", "--target", "pendulum-damped", "--run"]).arg(&out),
    ));
    assert_eq!(e["eval"]["mean_return"], m[0]["eval"]["mean_return"], "{e}");
    assert_eq!(e["env_steps_trained"], 400);
    // A new finetuning run starts from the finetuned policy (the learner its checkpoint keeps).
    let again = dir.join("again");
    run_ok(&mut finetune(&out, &wm, &again, &cfg, "1"));
    let rc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(again.join("config.json")).unwrap()).unwrap();
    assert!(rc["policy"].as_str().unwrap().ends_with("run/checkpoint/policy"), "{rc}");
    // A second run into the same directory is refused; nothing is overwritten.
    let (ok, _, err) = run(&mut finetune(&policy, &wm, &out, &cfg, "2"));
    assert!(!ok && err.contains("holds a run already"), "{err}");
    assert_eq!(metrics(&out).len(), 1);
    // Kill a resumed run during its third epoch (after the second's checkpoint).
    let mut child = lift()
        .args(["finetune", "--epochs", "6", "--resume".as_ref(), out.as_os_str().to_str().unwrap()])
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while complete_lines(&out) < 2 {
        assert!(t0.elapsed().as_secs() < 300, "the resumed run made no progress");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    // Wait for the second epoch's checkpoint (written after its metrics line).
    while try_state(&out).is_none_or(|s| s["epochs_done"] != 2) {
        assert!(t0.elapsed().as_secs() < 300);
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = state(&out)["epochs_done"].as_u64().unwrap() as usize;
    let lines = metrics(&out).len();
    assert!(done >= 2 && lines >= done, "{done} epochs saved, {lines} metric lines");
    run_ok(lift().args(["finetune", "--epochs", "4", "--resume", out.to_str().unwrap()]));
    let m = metrics(&out);
    // Every epoch after the last checkpoint ran again from it; env data continue where it ended.
    let st = state(&out);
    assert_eq!(st["epochs_done"], 4);
    assert_eq!(st["pushed"], 200 + 4 * 200, "{st}");
    assert_eq!(st["buffer_rows"], 1000);
    assert_eq!(m.last().unwrap()["epoch"], 3);
    assert_eq!(m.last().unwrap()["env_steps"], 1000);
    // `lift plot` knows a finetuning run: return, episode length, losses, imagined rollouts.
    let out_plots = dir.join("plots");
    let written = crate::support::last_json(&run_ok(
        lift().args(["plot", "--run"]).arg(&out).arg("--out").arg(&out_plots),
    ));
    let names: Vec<&str> =
        written.as_array().unwrap().iter().map(|w| w["figure"].as_str().unwrap()).collect();
    assert_eq!(names, ["return", "episode_length", "losses", "rollout"]);
    // The baselines and the ablation run one epoch each: SAC without a model (no rollouts),
    // MBPO with a fresh ensemble, SSRL from scratch, LIFT without a pretrained model.
    for (method, wm_arg, name) in [
        ("sac", None, "sac"),
        ("mbpo", Some("none"), "mbpo"),
        ("ssrl", Some("none"), "ssrl"),
        ("lift", Some("none"), "nowm"),
    ] {
        let o = dir.join(name);
        let mut c = lift();
        c.args(["finetune", "--target", "pendulum-damped", "--epochs", "1", "--method", method])
            .arg("--policy")
            .arg(&policy)
            .arg("--out")
            .arg(&o)
            .arg("--config")
            .arg(&cfg);
        if let Some(w) = wm_arg {
            c.args(["--wm", w]);
        }
        run_ok(&mut c);
        let r = &metrics(&o)[0];
        assert_eq!(r["method"], method, "{name}");
        assert_eq!(r["env_steps"], 400, "{name}");
        assert_eq!(r["rollout"]["rows"].as_u64().unwrap() > 0, method != "sac", "{name}: {r}");
        assert_eq!(r["model_fit"].is_null(), method == "sac", "{name}");
    }
}

#[test]
fn bad_finetune_inputs_are_one_line_errors_naming_the_culprit() {
    if crate::gpu!().is_none() {
        return;
    }
    let dir = scratch("ft_cli", "bad");
    let (policy, wm) = sources(&dir);
    let cfg = dir.join("ft.toml");
    std::fs::write(&cfg, FT_CONFIG).unwrap();
    let check = |c: &mut std::process::Command, needles: &[&str]| {
        let (ok, _, err) = run(c);
        assert!(!ok, "accepted: {err}");
        let last = err.trim().lines().last().unwrap_or("").to_string();
        for n in needles {
            assert!(err.contains(n), "`{n}` not in: {err}");
        }
        assert!(!last.is_empty());
    };
    // A world model where a policy is expected, and the reverse.
    check(&mut finetune(&wm, &wm, &dir.join("o1"), &cfg, "1"), &["--policy", "state.json"]);
    check(&mut finetune(&policy, &policy, &dir.join("o2"), &cfg, "1"), &["--wm", "state.json"]);
    // A target file with an unknown key.
    let bad_target = dir.join("target.toml");
    std::fs::write(&bad_target, "name = \"x\"\n[pendulum]\nmas = 2.0\n").unwrap();
    check(&mut finetune_to(&policy, &wm, &dir.join("o3"), &cfg, "1", &bad_target), &["target.toml", "mas"]);
    // An unknown [finetune] key.
    let bad_cfg = dir.join("bad.toml");
    std::fs::write(&bad_cfg, "[finetune]\nhupts = 3\n").unwrap();
    check(&mut finetune(&policy, &wm, &dir.join("o4"), &bad_cfg, "1"), &["bad.toml", "hupts"]);
    // A policy of another task.
    let t1 = dir.join("t1");
    run_ok(
        lift()
            .args([
                "pretrain",
                "--task",
                "t1-lowdim-sim-finetune",
                "--steps",
                "2",
                "--envs",
                "2",
                "--eval-envs",
                "2",
            ])
            .arg("--out")
            .arg(&t1),
    );
    check(&mut finetune(&t1, &wm, &dir.join("o5"), &cfg, "1"), &["--policy", "t1-lowdim-sim-finetune"]);
    // SAC takes no model; an unknown method.
    let mut c = finetune(&policy, &wm, &dir.join("o6"), &cfg, "1");
    c.args(["--method", "sac"]);
    check(&mut c, &["--wm", "sac"]);
    let mut c = finetune(&policy, &wm, &dir.join("o7"), &cfg, "1");
    c.args(["--method", "dreamer"]);
    check(&mut c, &["--method", "dreamer"]);
    // Resuming a directory that is no finetuning run.
    check(lift().args(["finetune", "--resume"]).arg(&policy), &["--resume", "config.json"]);
    for o in ["o1", "o2", "o3", "o4", "o5", "o6", "o7"] {
        assert!(!dir.join(o).join("config.json").exists(), "{o}: a refused run wrote its config");
    }
}

/// The bridge: a separate process plays the robot from the simulated target (it acts with the
/// policy lift publishes and drops batches into the inbox); `lift finetune --bridge` trains on
/// them. An empty bridge times out, and a corrupt batch is refused, each with one line naming
/// the directory or file.
#[test]
fn finetune_through_the_bridge_with_a_process_playing_the_robot() {
    if crate::gpu!().is_none() {
        return;
    }
    let dir = scratch("ft_cli", "bridge");
    let (policy, wm) = sources(&dir);
    let cfg = dir.join("ft.toml");
    std::fs::write(&cfg, FT_CONFIG).unwrap();
    let bridge = dir.join("bridge");
    let robot = lift()
        .args([
            "bridge",
            "robot",
            "--target",
            "pendulum-damped",
            "--rows",
            "100",
            "--batches",
            "6",
            "--timeout",
            "120",
        ])
        .arg("--dir")
        .arg(&bridge)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = dir.join("run");
    let mut c = finetune(&policy, &wm, &out, &cfg, "2");
    c.arg("--bridge").arg(&bridge);
    run_ok(&mut c);
    let played = robot.wait_with_output().unwrap();
    assert!(played.status.success(), "robot: {}", String::from_utf8_lossy(&played.stderr));
    let m = metrics(&out);
    assert_eq!((m[0]["env_steps"].as_u64(), m[1]["env_steps"].as_u64()), (Some(400), Some(600)));
    assert_eq!(state(&out)["pushed"], 600);
    let names = |sub: &str| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(bridge.join(sub))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| !n.starts_with('.'))
            .collect();
        v.sort();
        v
    };
    assert_eq!(names("used").len(), 6, "{:?}", names("used"));
    assert!(names("inbox").is_empty(), "{:?}", names("inbox"));
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(bridge.join("policy.json")).unwrap()).unwrap();
    assert_eq!((p["version"].as_u64(), p["epoch"].as_u64()), (Some(2), Some(2)));
    assert!(bridge.join("policy/000002/checkpoint/actor.bpk").exists());
    // An empty bridge: nothing arrives.
    let empty = dir.join("empty");
    let mut c = finetune(&policy, &wm, &dir.join("o_empty"), &cfg, "1");
    c.arg("--bridge").arg(&empty).args(["--bridge-timeout", "1"]);
    let (ok, _, err) = run(&mut c);
    assert!(!ok && err.contains("inbox") && err.contains("0 of 200 transitions"), "{err}");
    // A corrupt batch.
    let bad = dir.join("bad");
    std::fs::create_dir_all(bad.join("inbox/batch_000000")).unwrap();
    std::fs::write(bad.join("inbox/batch_000000/batch.json"), "{ not json").unwrap();
    let mut c = finetune(&policy, &wm, &dir.join("o_bad"), &cfg, "1");
    c.arg("--bridge").arg(&bad).args(["--bridge-timeout", "5"]);
    let (ok, _, err) = run(&mut c);
    assert!(!ok && err.contains("batch_000000/batch.json") && err.contains("not a batch record"), "{err}");
}

/// T1 end to end through the binary (CI-sized; docs/finetune.md, "Shown on T1"): a short
/// `t1-lowdim-sim-finetune` pretraining run with its transition log, a world model trained on
/// the log, then `lift finetune` in the shipped sim-to-sim target at `--speed 0.6`: metrics per
/// epoch with imagined rows judged by the target task's kernel, the forward speed of the
/// evaluation, the target's settings recorded, a resumed epoch, and an epoch through the bridge
/// with a process playing the humanoid target as the robot. A pendulum policy is refused by the
/// humanoid target.
#[test]
fn t1_finetunes_in_the_sim_to_sim_target_end_to_end() {
    if crate::gpu!().is_none() {
        return;
    }
    let dir = scratch("ft_cli", "t1");
    let (policy, log, wm) = (dir.join("policy"), dir.join("log"), dir.join("wm"));
    run_ok(
        lift()
            .args(["pretrain", "--task", "t1-lowdim-sim-finetune", "--steps", "1024", "--envs", "16"])
            .args(["--eval-every", "0", "--eval-envs", "2", "--out"])
            .arg(&policy)
            .arg("--log-transitions")
            .arg(&log),
    );
    let wm_cfg = dir.join("wm.toml");
    std::fs::write(&wm_cfg, WM_CONFIG).unwrap();
    run_ok(
        lift().args(["wm", "train", "--data"]).arg(&log).arg("--out").arg(&wm).arg("--config").arg(&wm_cfg),
    );
    // The gap before finetuning: `lift eval` of the policy in the target.
    let e = run_ok(
        lift()
            .args(["eval", "--envs", "2", "--target", "t1-sim-to-sim", "--speed", "1.0", "--run"])
            .arg(&policy),
    );
    let e: serde_json::Value = serde_json::from_str(e.trim().lines().last().unwrap()).unwrap();
    assert_eq!(e["target"], "t1-sim-to-sim");
    assert!(e["eval"]["mean_forward_speed"].as_f64().unwrap().is_finite());
    let (ok, _, err) =
        run(lift().args(["eval", "--envs", "2", "--target", "pendulum-damped", "--run"]).arg(&policy));
    assert!(!ok && err.contains("--target pendulum-damped"), "{err}");
    let cfg = dir.join("ft.toml");
    std::fs::write(
        &cfg,
        format!("{FT_CONFIG}prefill_steps = 200\nsteps_per_epoch = 100\ndrift_horizon = 5\n"),
    )
    .unwrap();
    let out = dir.join("ft");
    let target = Path::new("t1-sim-to-sim");
    let mut c = finetune_to(&policy, &wm, &out, &cfg, "2", target);
    c.args(["--speed", "0.6"]);
    let stdout = run_ok(&mut c);
    let summary: serde_json::Value = serde_json::from_str(stdout.trim().lines().last().unwrap()).unwrap();
    assert_eq!(summary["target"], "t1-sim-to-sim");
    let lines = metrics(&out);
    assert_eq!(lines.len(), 2);
    for (e, m) in lines.iter().enumerate() {
        assert_eq!(m["epoch"], e as u64);
        assert!(m["rollout"]["rows"].as_u64().unwrap() > 0, "epoch {e}: no imagined rows kept: {m}");
        let v = m["eval"]["mean_forward_speed"].as_f64().expect("forward speed");
        assert!(v.is_finite() && v.abs() < 5.0, "{v}");
        assert!(m["rollout_steps_per_s"].as_f64().unwrap() > 0.0);
        // The model's closed-loop drift over 5 steps from the epoch's own rows.
        let d = &m["drift"];
        assert_eq!(d["starts"], 32, "epoch {e}: {d}");
        let at = d["at"].as_array().unwrap();
        assert_eq!(at.iter().map(|a| a["h"].as_u64().unwrap()).collect::<Vec<_>>(), vec![1, 2, 5]);
        for a in at {
            for k in ["model_speed", "target_speed", "speed_rmse", "model_return", "target_return"] {
                assert!(a[k].as_f64().unwrap().is_finite(), "epoch {e}: {k} in {a}");
            }
        }
    }
    // env steps: prefill 200 + 100 per epoch.
    assert_eq!(lines[1]["env_steps"], 400);
    // `lift plot` draws a humanoid run's forward speed as well.
    let plots = dir.join("plots");
    let written =
        crate::support::last_json(&run_ok(lift().args(["plot", "--run"]).arg(&out).arg("--out").arg(&plots)));
    let names: Vec<&str> =
        written.as_array().unwrap().iter().map(|w| w["figure"].as_str().unwrap()).collect();
    assert!(names.contains(&"forward_speed"), "{names:?}");
    let rc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("config.json")).unwrap()).unwrap();
    let task = &rc["target"]["humanoid"]["task"];
    assert_eq!(task["fixed_command"], serde_json::json!([0.6, 0.0, 0.0]));
    assert_eq!(task["robot"], "t1_12dof_box");
    assert_eq!(rc["target"]["humanoid"]["sim"]["impedance"], 0.9);
    // Resume for one more epoch: the env steps continue.
    run_ok(lift().args(["finetune", "--epochs", "3", "--resume"]).arg(&out));
    let lines = metrics(&out);
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[2]["env_steps"], 500);
    // The finetuned policy is a run of its own. `lift eval` in the target with the run's
    // evaluation envs and seed reproduces its last evaluation (and so acts with the finetuned
    // learner, not the pretrained one it started from) ...
    let e = crate::support::last_json(&run_ok(
        lift()
            .args([
                "eval",
                "--envs",
                "4",
                "--seed",
                "7",
                "--target",
                "t1-sim-to-sim",
                "--speed",
                "0.6",
                "--run",
            ])
            .arg(&out),
    ));
    assert_eq!(e["eval"]["mean_return"], lines[2]["eval"]["mean_return"], "{e}");
    assert_eq!(e["eval"]["mean_forward_speed"], lines[2]["eval"]["mean_forward_speed"], "{e}");
    assert_eq!(e["env_steps_trained"], 500);
    // ... `lift export` writes it with the policy's own task and the target steps it learned
    // from, and `lift render` draws it in the target.
    let onnx = dir.join("ft.onnx");
    let meta = crate::support::last_json(&run_ok(
        lift().args(["export", "--json", "--run"]).arg(&out).arg("--out").arg(&onnx),
    ));
    assert_eq!(
        (meta["task"].as_str(), meta["env_steps"].as_str()),
        (Some("t1-lowdim-sim-finetune"), Some("500"))
    );
    assert!(std::fs::metadata(&onnx).unwrap().len() > 10_000);
    let gif = dir.join("ft.gif");
    let r = crate::support::last_json(&run_ok(
        lift()
            .args(["render", "--target", "t1-sim-to-sim", "--speed", "0.6", "--steps", "4", "--every", "2"])
            .args(["--size", "32x32", "--run"])
            .arg(&out)
            .arg("--out")
            .arg(&gif),
    ));
    // The first state and every second of 4 steps.
    assert_eq!(r["frames"], 3, "{r}");
    // Imagined transitions, the recorded ones and the model's one-step predictions of those,
    // paid term by term by the same code: every term of the target's reward in each, finite.
    for key in ["terms", "real_terms", "model_terms"] {
        let t = if key == "terms" { &lines[2]["rollout"][key] } else { &lines[2][key] };
        let t = t.as_object().unwrap_or_else(|| panic!("{key}: {}", lines[2]));
        assert!(t.contains_key("tracking_lin_vel_x") && t.contains_key("survival"), "{key}: {t:?}");
        assert!(t.values().all(|v| v.as_f64().is_some_and(f64::is_finite)), "{key}: {t:?}");
    }
    // Through the bridge: a separate process plays the humanoid target as the robot (prefill
    // 200 + one epoch of 100 target steps = 3 batches of 100 transitions).
    let bridge = dir.join("bridge");
    let robot = lift()
        .args(["bridge", "robot", "--target", "t1-sim-to-sim", "--speed", "0.6", "--rows", "100"])
        .args(["--batches", "3", "--timeout", "300", "--dir"])
        .arg(&bridge)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let bridged = dir.join("ft_bridge");
    let mut c = finetune_to(&policy, &wm, &bridged, &cfg, "1", target);
    c.args(["--speed", "0.6", "--bridge"]).arg(&bridge);
    run_ok(&mut c);
    let played = robot.wait_with_output().unwrap();
    assert!(played.status.success(), "robot: {}", String::from_utf8_lossy(&played.stderr));
    let m = metrics(&bridged);
    assert_eq!((m.len(), m[0]["env_steps"].as_u64()), (1, Some(300)));
    assert!(m[0]["rollout"]["rows"].as_u64().unwrap() > 0);
    assert_eq!(state(&bridged)["pushed"], 300);
    // A finetuning run without its policy's record (as runs made before it was kept) is a
    // one-line error naming the missing file.
    std::fs::remove_file(bridged.join("checkpoint/policy/config.json")).unwrap();
    let (ok, _, err) = run(lift().args(["eval", "--envs", "1", "--run"]).arg(&bridged));
    assert!(!ok && err.contains("checkpoint/policy/config.json") && err.trim().lines().count() == 1, "{err}");
    let mut used: Vec<_> =
        std::fs::read_dir(bridge.join("used")).unwrap().map(|e| e.unwrap().path()).collect();
    used.sort();
    assert_eq!(used.len(), 3, "{used:?}");
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(used[0].join("batch.json")).unwrap()).unwrap();
    assert_eq!(b["task"], "t1-lowdim-sim-finetune");
    let d = &b["dims"];
    assert_eq!(
        (d["obs"].as_u64(), d["privileged"].as_u64(), d["action"].as_u64()),
        (Some(47), Some(55), Some(12))
    );
    let (ok, _, err) = run(lift()
        .args(["bridge", "robot", "--target", "pendulum-damped", "--speed", "1"])
        .args(["--batches", "1", "--dir"])
        .arg(dir.join("b2")));
    assert!(!ok && err.contains("--speed"), "{err}");
    // A pendulum policy in the humanoid target.
    let pend = dir.join("pend");
    let (pp, pwm) = sources(&pend);
    let (ok, _, err) = run(&mut finetune_to(&pp, &pwm, &dir.join("bad"), &cfg, "1", target));
    assert!(!ok && err.contains("--policy") && err.contains("t1-lowdim-sim-finetune"), "{err}");
    let (ok, _, err) = run(lift()
        .args(["render", "--target", "t1-sim-to-sim", "--steps", "2", "--run"])
        .arg(&pp)
        .arg("--out")
        .arg(dir.join("bad.gif")));
    assert!(!ok && err.contains("--target t1-sim-to-sim") && err.contains("`pendulum` run"), "{err}");
}
