//! Users' tools end to end, each checked by an independent reader: `lift export` against ONNX
//! Runtime (and onnx's checker), the TensorBoard event files against TensorBoard's own loader
//! (after a resume, whose rolled-back steps it must drop), `lift plot` by its pixels, and
//! `lift sweep` against the Optuna study it wrote. The Python checkers live in tests/python and
//! run in the .venv that scripts/setup_python.sh makes (`LIFT_PYTHON`); without it these tests
//! fail with a message saying so.

use std::path::{Path, PathBuf};

use crate::support::{Rng, last_json, lift, metrics, run, run_ok};

fn scratch(name: &str) -> PathBuf {
    crate::support::scratch("tools", name)
}

/// The Python with the checkers' packages.
fn python() -> PathBuf {
    let p = std::env::var_os("LIFT_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python"));
    assert!(
        p.exists(),
        "{}: missing; run `bash scripts/setup_python.sh` (scripts/test.sh does)",
        p.display()
    );
    p
}

fn checker(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python").join(name)
}

/// Run a Python checker: its JSON line, or a panic with its stderr.
fn check(script: &str, args: &[&std::ffi::OsStr]) -> serde_json::Value {
    let out = std::process::Command::new(python()).arg(checker(script)).args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{script}: {stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    last_json(&stdout)
}

/// `lift pretrain` on the pendulum with small settings (normalized observations, so the
/// export's normalization is exercised), checkpoints and evaluations every 20 batched steps.
fn pendulum(dir: &Path, steps: usize, resume: bool) {
    let cfg = dir.with_file_name("pendulum.toml");
    std::fs::write(&cfg, "[train]\nupdates_per_step = 1\nmin_fill = 64\nnormalize = true\n").unwrap();
    let mut c = lift();
    c.args(["pretrain", "--task", "pendulum", "--steps", &steps.to_string(), "--eval-every", "20"])
        .args(["--checkpoint-every", "20"]);
    if resume {
        c.arg("--resume").arg(dir);
    } else {
        c.args(["--envs", "4", "--seed", "3", "--eval-envs", "4", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(dir);
    }
    run_ok(&mut c);
}

/// Random observation rows and burn's deterministic actions for them, from the run's
/// checkpoint, as the checkers' JSON.
fn cases(run_dir: &Path, rows: usize, seed: u64) -> serde_json::Value {
    let (mut policy, _) = lift::rl::load_policy(run_dir, &burn::tensor::Device::flex()).unwrap();
    let dims = policy.dims();
    let d = dims.obs;
    let mut rng = Rng::new(seed);
    // Wide enough to reach the normalizer's clip on some entries.
    let obs: Vec<f32> = (0..rows * d).map(|_| rng.uniform(-8.0, 8.0) as f32).collect();
    let act = policy.act(obs.clone());
    let a = dims.action;
    serde_json::json!({
        "obs": obs.chunks(d).map(|r| r.to_vec()).collect::<Vec<_>>(),
        "action": act.chunks(a).map(|r| r.to_vec()).collect::<Vec<_>>(),
    })
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn export_plot_and_tensorboard_of_a_resumed_pendulum_run_pass_independent_readers() {
    crate::support::ctx().expect("adapter");
    let dir = scratch("pendulum");
    let r = dir.join("run");
    pendulum(&r, 400, false);
    // Continue to 600 steps, then go back to the checkpoint at 400 (as a kill before the next
    // checkpoint would) and resume to 800: steps 404–600 of the second part are rolled back,
    // in metrics.jsonl and, through the third event file's restart marker, in TensorBoard.
    let ck = dir.join("checkpoint-400");
    std::fs::rename(r.join("checkpoint"), &ck).unwrap();
    copy_dir(&ck, &r.join("checkpoint"));
    pendulum(&r, 600, true);
    std::fs::remove_dir_all(r.join("checkpoint")).unwrap();
    std::fs::rename(&ck, r.join("checkpoint")).unwrap();
    pendulum(&r, 800, true);
    let files = lift::logs::tensorboard::event_files(&r).unwrap();
    assert_eq!(files.len(), 3, "one event file per process");
    let records = metrics(&r);
    assert_eq!(records.len(), 200, "the rolled-back records moved aside");
    let tb = check(
        "check_tensorboard.py",
        &[
            r.as_os_str(),
            "env_steps".as_ref(),
            "losses/critic".as_ref(),
            "eval/mean_return".as_ref(),
            "updates".as_ref(),
        ],
    );
    assert_eq!(tb["tags"]["updates"]["points"], 200, "{tb}");

    // Export: ONNX Runtime agrees with burn's actor on random rows.
    let onnx = dir.join("policy.onnx");
    let out = run_ok(lift().args(["export", "--json", "--run"]).arg(&r).arg("--out").arg(&onnx));
    let meta = last_json(&out);
    assert_eq!(meta["task"], "pendulum");
    assert_eq!(meta["control_period_s"], "0.05");
    let cases_path = dir.join("cases.json");
    std::fs::write(&cases_path, cases(&r, 64, 9).to_string()).unwrap();
    let ort = check("check_onnx.py", &[onnx.as_os_str(), cases_path.as_os_str()]);
    assert_eq!(ort["rows"], 64);
    assert!(ort["max_abs_diff"].as_f64().unwrap() <= 1e-5, "{ort}");

    // Plot: one figure per metric family, the return curve drawn in the first colour.
    let plots = dir.join("plots");
    let out = run_ok(lift().args(["plot", "--run"]).arg(&r).arg("--out").arg(&plots));
    let written = last_json(&out);
    let names: Vec<&str> =
        written.as_array().unwrap().iter().map(|w| w["figure"].as_str().unwrap()).collect();
    for f in ["return", "return_wallclock", "episode_length", "losses", "alpha", "throughput"] {
        assert!(names.contains(&f), "{f} missing from {names:?}");
    }
    let png = std::fs::File::open(plots.join("return.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(png)).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut buf).unwrap();
    let c = lift::plot::PALETTE[0];
    let curve = buf.chunks(3).filter(|p| *p == [c.0, c.1, c.2]).count();
    assert!(curve > 200, "the evaluation return curve is drawn ({curve} pixels)");
    let svg = run_ok(lift().args(["plot", "--format", "svg", "--run"]).arg(&r).arg("--out").arg(&plots));
    assert!(svg.contains("return.svg"));
    let text = std::fs::read_to_string(plots.join("return.svg")).unwrap();
    assert!(text.starts_with("<svg") && text.contains("<polyline"), "an SVG with the curve");
    // A file name gives that one figure (the kind's first by default, or --figure), a
    // directory all of them.
    let one = dir.join("curves.png");
    let w = last_json(&run_ok(lift().args(["plot", "--run"]).arg(&r).arg("--out").arg(&one)));
    assert!(one.is_file(), "{} is a file", one.display());
    assert_eq!((w.as_array().unwrap().len(), w[0]["figure"].as_str()), (1, Some("return")), "{w}");
    let one_svg = dir.join("length.svg");
    let args = ["plot", "--figure", "episode_length", "--run"];
    let w = last_json(&run_ok(lift().args(args).arg(&r).arg("--out").arg(&one_svg)));
    assert_eq!(w[0]["figure"], "episode_length");
    assert!(std::fs::read_to_string(&one_svg).unwrap().starts_with("<svg"));

    // Bad input: one line each, naming what to fix.
    let bad = |args: &[&std::ffi::OsStr]| {
        let (ok, _, err) = run(lift().args(args));
        assert!(!ok);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        err
    };
    let e = bad(&[
        "plot".as_ref(),
        "--figure".as_ref(),
        "nope".as_ref(),
        "--run".as_ref(),
        r.as_os_str(),
        "--out".as_ref(),
        dir.join("x.png").as_os_str(),
    ]);
    assert!(e.contains("no figure `nope`") && e.contains("episode_length"), "{e}");
    let missing = dir.join("nope").join("policy.onnx");
    let e = bad(&["export".as_ref(), "--run".as_ref(), r.as_os_str(), "--out".as_ref(), missing.as_os_str()]);
    assert!(e.contains("does not exist") && e.contains("nope"), "{e}");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::copy(r.join("config.json"), empty.join("config.json")).unwrap();
    let e =
        bad(&["export".as_ref(), "--run".as_ref(), empty.as_os_str(), "--out".as_ref(), onnx.as_os_str()]);
    assert!(e.contains("no checkpoint"), "{e}");
    let e = bad(&[
        "render".as_ref(),
        "--run".as_ref(),
        empty.as_os_str(),
        "--out".as_ref(),
        dir.join("r.gif").as_os_str(),
    ]);
    assert!(e.contains("no robot to render"), "{e}");
    let e = bad(&["plot".as_ref(), "--run".as_ref(), dir.join("absent").as_os_str()]);
    assert!(e.contains("absent") && e.contains("no such run directory"), "{e}");
    finished_run_refuses_and_one_killed_before_its_final_evaluation_finishes(&r, "pendulum", 800, 200);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_humanoid_policy_exports_with_its_layout_and_onnx_runtime_agrees() {
    crate::support::ctx().expect("adapter");
    let dir = scratch("t1");
    let cfg = dir.join("small.toml");
    std::fs::write(
        &cfg,
        "envs = 16\n[train]\nupdates_per_step = 1\nmin_fill = 32\nreplay_capacity = 1024\n\
         [train.sac]\nactor_hidden = [32, 32]\ncritic_hidden = [32, 32]\nbatch = 32\n",
    )
    .unwrap();
    let r = dir.join("run");
    run_ok(
        lift()
            .args(["pretrain", "--task", "t1-lowdim-joystick", "--steps", "64", "--eval-every", "0"])
            .args(["--eval-envs", "2", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&r),
    );
    let onnx = dir.join("t1.onnx");
    let meta = last_json(&run_ok(lift().args(["export", "--json", "--run"]).arg(&r).arg("--out").arg(&onnx)));
    let order: Vec<String> = serde_json::from_str(meta["action_order"].as_str().unwrap()).unwrap();
    assert_eq!(order.len(), 12);
    let pose: Vec<f64> = serde_json::from_str(meta["default_joint_pose"].as_str().unwrap()).unwrap();
    assert_eq!(pose.len(), 12);
    let layout: Vec<serde_json::Value> = serde_json::from_str(meta["obs_layout"].as_str().unwrap()).unwrap();
    let width: u64 = layout.iter().map(|f| f["len"].as_u64().unwrap()).sum();
    let st = lift::rl::checkpoint::read_state(&r).unwrap();
    assert_eq!(width as usize, st.dims.obs, "the layout covers the observation row");
    assert_eq!(meta["action_scale"], "1", "the low-dim task's action scale");
    let cases_path = dir.join("cases.json");
    std::fs::write(&cases_path, cases(&r, 32, 4).to_string()).unwrap();
    let ort = check("check_onnx.py", &[onnx.as_os_str(), cases_path.as_os_str()]);
    assert!(ort["max_abs_diff"].as_f64().unwrap() <= 1e-5, "{ort}");
    assert_eq!(ort["task"], "t1-lowdim-joystick");
    // The run's policy renders; a copy of the run without its checkpoint does not.
    let out = run_ok(
        lift()
            .args(["render", "--steps", "2", "--every", "2", "--size", "64x48", "--run"])
            .arg(&r)
            .arg("--out")
            .arg(dir.join("t1.gif")),
    );
    assert_eq!(last_json(&out)["frames"], 2);
    // On another task of the same row widths (the rough terrain) the policy renders; on a task
    // of other widths (the 23-DoF T1) it is refused in one line.
    let out = run_ok(
        lift()
            .args(["render", "--steps", "2", "--every", "2", "--size", "64x48"])
            .args(["--task", "t1-lowdim-joystick-rough", "--run"])
            .arg(&r)
            .arg("--out")
            .arg(dir.join("rough.gif")),
    );
    assert_eq!(last_json(&out)["frames"], 2);
    let (ok, _, e) = run(lift()
        .args(["render", "--task", "t1-joystick", "--run"])
        .arg(&r)
        .arg("--out")
        .arg(dir.join("g.gif")));
    assert!(!ok && e.contains("differ") && e.trim().lines().count() == 1, "{e}");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::copy(r.join("config.json"), empty.join("config.json")).unwrap();
    let (ok, _, e) = run(lift().args(["render", "--run"]).arg(&empty).arg("--out").arg(dir.join("e.gif")));
    assert!(!ok && e.contains("no checkpoint") && e.trim().lines().count() == 1, "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_two_trial_optuna_sweep_on_the_pendulum_is_recorded_in_its_journal() {
    crate::support::ctx().expect("adapter");
    let dir = scratch("sweep");
    let space = dir.join("space.json");
    std::fs::write(
        &space,
        r#"{"train.sac.lr_actor": {"name": "FloatDistribution", "attributes": {"low": 1e-4, "high": 1e-3, "log": true}},
            "train.updates_per_step": {"name": "IntDistribution", "attributes": {"low": 1, "high": 2}}}"#,
    )
    .unwrap();
    let journal = dir.join("journal.log");
    let optuna = python().with_file_name("optuna");
    let sweep = |trials: &str, envs: &[(&str, &str)]| {
        let mut c = lift();
        c.args(["sweep", "--study", "pendulum-test", "--storage-class", "JournalFileBackend", "--storage"])
            .arg(&journal)
            .arg("--space")
            .arg(&space)
            .args(["--trials", trials, "--task", "pendulum", "--steps", "200", "--out"])
            .arg(dir.join("trials"))
            .arg("--optuna")
            .arg(&optuna)
            .args(["--", "--envs", "4", "--eval-every", "0", "--eval-envs", "4", "--no-tensorboard"]);
        for (k, v) in envs {
            c.env(k, v);
        }
        run(&mut c)
    };
    let (ok, stdout, err) = sweep("2", &[]);
    assert!(ok, "{err}");
    let summary = last_json(&stdout);
    assert_eq!(summary["trials"].as_array().unwrap().len(), 2);
    // A third trial whose run fails (a lost device) is told as a failed trial.
    let (ok, _, err) = sweep("1", &[("LIFT_FAULT_LOSE_DEVICE_AFTER", "1")]);
    assert!(ok, "{err}");
    assert!(err.contains("failed trial"), "{err}");
    let study = check(
        "check_sweep.py",
        &[
            journal.as_os_str(),
            "pendulum-test".as_ref(),
            dir.join("trials").as_os_str(),
            "2".as_ref(),
            "1".as_ref(),
        ],
    );
    assert_eq!(study["direction"], "MAXIMIZE");
    // A parameter no preset has is refused before any trial runs.
    std::fs::write(&space, r#"{"train.sac.learning_rate": {"name": "FloatDistribution", "attributes": {"low": 0.1, "high": 0.2}}}"#)
        .unwrap();
    let (ok, _, err) = sweep("1", &[]);
    assert!(!ok);
    assert!(err.contains("learning_rate") && err.contains("--space"), "{err}");
    let trials = std::fs::read_dir(dir.join("trials")).unwrap().count();
    assert_eq!(trials, 6, "three runs and their override files, nothing for the refused space");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Whether an RGB pixel has the robot's hue (orange: red well above green, green above blue),
/// whatever the shading.
fn orange(p: &[u8]) -> bool {
    let (r, g, b) = (p[0] as f64, p[1] as f64, p[2] as f64);
    r > 60.0 && r > 1.4 * g && g > 1.4 * b
}

#[test]
fn rendered_frames_show_the_robot_where_the_host_projection_puts_it_and_change_as_it_moves() {
    let ctx = crate::support::ctx().expect("adapter");
    let task = lift::envs::TaskConfig::preset("t1-lowdim-joystick").unwrap();
    let spec = lift::render::RolloutSpec {
        sim: lift::envs::VecEnv::default_sim(&task),
        task,
        steps: 12,
        seed: 2,
        width: 160,
        height: 120,
        every: 4,
        contacts: true,
    };
    let rec = lift::render::record(ctx, &spec, lift::render::Policy::Random).unwrap();
    assert_eq!(rec.frames.len(), 4, "the first state and every 4th of 12 steps");
    let (w, h) = (160usize, 120usize);
    for (f, (frame, cam)) in rec.frames.iter().zip(&rec.cameras).enumerate() {
        assert_eq!(frame.len(), 3 * w * h);
        // The base (the pelvis's collision box) projects (host, f64) onto robot-coloured
        // pixels: the pipeline's transform agrees with the host camera.
        let base = rec.bases[f];
        let (px, py) = cam.project(base, w as u32, h as u32).unwrap();
        let near = |cx: f64, cy: f64, r: i64| {
            (-r..=r)
                .flat_map(move |dy| (-r..=r).map(move |dx| (cx as i64 + dx, cy as i64 + dy)))
                .filter(|&(x, y)| x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h)
                .any(|(x, y)| orange(&frame[(y as usize * w + x as usize) * 3..][..3]))
        };
        assert!(near(px, py, 4), "frame {f}: the base at pixel ({px:.0}, {py:.0}) is drawn");
        let robot_pixels = frame.chunks(3).filter(|p| orange(p)).count();
        assert!(robot_pixels > 40 && robot_pixels < w * h / 3, "frame {f}: {robot_pixels} robot pixels");
        // The top-left corner is sky, the bottom rows hold the ground (grey, not sky).
        assert_eq!(&frame[..3], &lift::render::SKY);
        let bottom = &frame[(h - 1) * w * 3..];
        assert!(
            bottom.chunks(3).all(|p| p != lift::render::SKY && p[0].abs_diff(p[2]) < 40),
            "frame {f}: ground below"
        );
    }
    // Random actions move the robot: consecutive frames differ.
    let changed = rec.frames[0].chunks(3).zip(rec.frames[3].chunks(3)).filter(|(a, b)| a != b).count();
    assert!(changed > 100, "{changed} pixels changed");
}

#[test]
fn lift_render_writes_gif_and_png_frames_and_refuses_bad_output_in_one_line() {
    crate::support::ctx().expect("adapter");
    let dir = scratch("render");
    let gif_path = dir.join("roll.gif");
    let out = run_ok(
        lift()
            .args([
                "render",
                "--task",
                "t1-lowdim-joystick",
                "--policy",
                "random",
                "--steps",
                "6",
                "--every",
                "3",
            ])
            .args(["--size", "96x64", "--out"])
            .arg(&gif_path),
    );
    assert_eq!(last_json(&out)["frames"], 3);
    let mut dec = gif::DecodeOptions::new();
    dec.set_color_output(gif::ColorOutput::RGBA);
    let mut d = dec.read_info(std::fs::File::open(&gif_path).unwrap()).unwrap();
    let mut frames = 0;
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (96, 64));
        assert!(f.buffer.chunks(4).any(|p| orange(p)), "the robot is in the GIF frame");
        frames += 1;
    }
    assert_eq!(frames, 3);
    let frames_dir = dir.join("frames");
    run_ok(
        lift()
            .args([
                "render",
                "--task",
                "t1-lowdim-joystick",
                "--steps",
                "2",
                "--every",
                "1",
                "--size",
                "64x48",
                "--out",
            ])
            .arg(&frames_dir),
    );
    assert!(frames_dir.join("frame_0002.png").exists());
    let bad = |args: &[&str]| {
        let (ok, _, err) = run(lift().args(["render"]).args(args));
        assert!(!ok);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        err
    };
    let e = bad(&["--task", "t1-nope", "--out", dir.join("x.gif").to_str().unwrap()]);
    assert!(e.contains("t1-nope"), "{e}");
    let e = bad(&["--task", "t1-lowdim-joystick", "--out", dir.join("missing/x.gif").to_str().unwrap()]);
    assert!(e.contains("does not exist"), "{e}");
    let e = bad(&["--run", dir.to_str().unwrap(), "--out", dir.join("x.gif").to_str().unwrap()]);
    assert!(e.contains("config.json"), "{e}");
    // Without ffmpeg on PATH an .mp4 is refused before anything runs.
    let (ok, _, err) = run(lift()
        .env("PATH", dir.as_os_str())
        .args(["render", "--task", "t1-lowdim-joystick", "--out"])
        .arg(dir.join("x.mp4")));
    assert!(!ok && err.contains("ffmpeg is not installed") && err.trim().lines().count() == 1, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The shipped walking policy's run directory (`scripts/run.sh` names the same one).
fn shipped_walking_policy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies/t1-lowdim-joystick-cpu-walk-mirror-s0")
}

/// The walking policy shipped in `assets/policies/` (the `cpu-walk-mirror` recipe's seed-0 run
/// at 49.1 minutes, docs/PERF.md "A walking T1 on this CPU") still walks on this engine, exports,
/// and ONNX Runtime agrees with it: a regression check of the simulator, the task and the policy
/// path against a policy known to walk. Its 64 deterministic episodes (seed 1000) at a fixed
/// 1.0 m/s command measured 995.1 steps and 0.879 m/s here (256 episodes: 987.3 and 0.879,
/// `eval-1.0.json`); a policy that no longer walks falls within a few hundred steps, so the check
/// asks for ≥ 850 steps at 0.7–1.2 m/s, a margin for another machine's rounding of the same
/// chaotic rollouts.
#[test]
fn the_shipped_walking_policy_walks_at_the_commanded_speed_and_exports() {
    crate::support::ctx().expect("adapter");
    let shipped = shipped_walking_policy();
    assert!(shipped.join("checkpoint").is_dir(), "{}: no shipped checkpoint", shipped.display());
    let out = run_ok(
        lift()
            .args(["eval", "--envs", "64", "--seed", "1000", "--speed", "1.0", "--backend", "flex", "--run"])
            .arg(&shipped),
    );
    walks(&out, 0.7..=1.2);
    let dir = scratch("shipped");
    let onnx = dir.join("walk.onnx");
    run_ok(lift().args(["export", "--json", "--run"]).arg(&shipped).arg("--out").arg(&onnx));
    let cases_path = dir.join("cases.json");
    std::fs::write(&cases_path, cases(&shipped, 32, 5).to_string()).unwrap();
    let ort = check("check_onnx.py", &[onnx.as_os_str(), cases_path.as_os_str()]);
    assert!(ort["max_abs_diff"].as_f64().unwrap() <= 1e-5, "{ort}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `lift eval`'s summary `out` is of a walking policy: episodes of ≥ 850 steps on average (a
/// fallen policy lasts a few hundred) at a mean forward speed within `speeds` (m/s).
fn walks(out: &str, speeds: std::ops::RangeInclusive<f64>) {
    let r = &last_json(out)["eval"];
    let (length, speed) = (r["mean_length"].as_f64().unwrap(), r["mean_forward_speed"].as_f64().unwrap());
    assert!(length >= 850.0 && speeds.contains(&speed), "length {length}, forward speed {speed} m/s: {r}");
}

/// The finetuned policies shipped in `assets/policies/` (the walking policy after 2 × 10⁴ target
/// steps of finetuning in `t1-sim-to-sim` at 1.0 m/s: by SAC, docs/PERF.md "Finetuning at 1.0
/// and 1.5 m/s", and by LIFT, "The world model's closed-loop drift and the update mix") are
/// finetuning run directories the tools read as policies: each walks in its target (256
/// evaluation episodes, seed 7: 989.1 steps at 0.950 m/s and 992.5 at 0.954; the first 32 of
/// them: 972.6 steps at 0.945 m/s and 1,000 at 0.953 here; a fallen policy lasts a few hundred
/// steps, so the check asks for ≥ 850 steps at 0.8–1.1 m/s), and `lift collect` logs the SAC
/// one's transitions there with the target's task as the log's settings.
#[test]
fn the_shipped_finetuned_policy_walks_in_its_target_and_logs_like_a_pretraining_run() {
    crate::support::ctx().expect("adapter");
    let policies = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/policies");
    let shipped = policies.join("t1-sim-to-sim-1.0-finetuned-sac-s0");
    let target = ["--target", "t1-sim-to-sim", "--speed", "1.0", "--backend", "flex", "--run"];
    for dir in [shipped.clone(), policies.join("t1-sim-to-sim-1.0-finetuned-lift-s1")] {
        let out = run_ok(lift().args(["eval", "--envs", "32", "--seed", "7"]).args(target).arg(&dir));
        walks(&out, 0.8..=1.1);
    }
    let dir = scratch("shipped-ft");
    let log = dir.join("log");
    let o = run_ok(
        lift()
            .args(["collect", "--envs", "4", "--steps", "80", "--deterministic"])
            .args(target)
            .arg(&shipped)
            .arg("--out")
            .arg(&log),
    );
    assert_eq!(last_json(&o)["collect"]["transitions"], 80);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(log.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["meta"]["task_config"]["robot"], "t1_12dof_box", "{}", manifest["meta"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `lift collect`: a logging run of the shipped walking policy writes a transition log of every
/// field and row (the manifest's meta the run config it acted under, so the world model's reader
/// takes its settings), the deterministic policy's runs repeat bit for bit while the stochastic
/// actor's actions differ from them, and an existing log is never overwritten.
#[test]
fn a_logging_run_of_the_walking_policy_writes_a_log_of_every_transition() {
    crate::support::ctx().expect("adapter");
    let shipped = shipped_walking_policy();
    let dir = scratch("collect");
    let collect = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let o = run_ok(
            lift()
                .args([
                    "collect",
                    "--envs",
                    "16",
                    "--steps",
                    "320",
                    "--seed",
                    "3",
                    "--backend",
                    "flex",
                    "--run",
                ])
                .arg(&shipped)
                .arg("--out")
                .arg(&out)
                .args(extra),
        );
        (out, last_json(&o))
    };
    let (a, ra) = collect("det-a", &["--deterministic"]);
    let (b, _) = collect("det-b", &["--deterministic"]);
    let (c, rc) = collect("stochastic", &[]);
    assert_eq!(ra["collect"]["transitions"], 320, "{ra}");
    assert_eq!(
        (ra["collect"]["stochastic"].as_bool(), rc["collect"]["stochastic"].as_bool()),
        (Some(false), Some(true))
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("manifest.json")).unwrap()).unwrap();
    let meta: lift::rl::RunConfig =
        serde_json::from_value(manifest["meta"].clone()).expect("meta is a run config");
    assert_eq!((meta.task.as_str(), meta.envs), ("t1-lowdim-joystick", 16));
    let field = |d: &Path, f: &str| {
        let bytes = std::fs::read(d.join("chunk_000000").join(format!("{f}.npy"))).unwrap();
        lift::rl::translog::read_npy(&bytes).unwrap()
    };
    for f in ["privileged", "action", "next_privileged", "reward", "terminated", "truncated"] {
        let (rows, _, x) = field(&a, f);
        assert_eq!(rows, 320, "{f}");
        assert!(x.iter().all(|v| v.is_finite()), "{f}: a non-finite value");
        assert_eq!(x, field(&b, f).2, "{f}: two deterministic runs differ");
    }
    assert_ne!(field(&a, "action").2, field(&c, "action").2, "the stochastic actor acted as its mean");
    // The rows follow each other: an env's next privileged row is its next row unless it ended.
    let (_, p, next) = (field(&a, "privileged").0, field(&a, "privileged").2, field(&a, "next_privileged").2);
    let width = p.len() / 320;
    let done: Vec<bool> = field(&a, "terminated")
        .2
        .iter()
        .zip(field(&a, "truncated").2)
        .map(|(t, u)| *t != 0.0 || u != 0.0)
        .collect();
    for r in 0..320 - 16 {
        if !done[r] {
            assert_eq!(next[r * width..(r + 1) * width], p[(r + 16) * width..(r + 17) * width], "row {r}");
        }
    }
    let (ok, _, err) = run(lift()
        .args(["collect", "--envs", "16", "--steps", "32", "--backend", "flex", "--run"])
        .arg(&shipped)
        .arg("--out")
        .arg(&a));
    assert!(!ok && err.contains("--out") && err.contains("manifest.json"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `lift pretrain --algo ALGO` of a host learner end to end: periodic evaluations (the fixed
/// command too) and checkpoints, a resume, `lift eval`, `lift export` checked by ONNX Runtime,
/// `lift render`, and the refusals of finetuning and stochastic logging, which start from SAC
/// policies. `table` shrinks the preset; an iteration collects `per` env steps of 4 envs.
fn host_run_end_to_end(algo: &str, preset: &str, table: &str, per: u64, eval_every: u64) {
    crate::support::ctx().expect("adapter");
    let dir = scratch(algo);
    std::fs::create_dir_all(&dir).unwrap();
    let r = dir.join("run");
    let cfg = dir.join("small.toml");
    std::fs::write(&cfg, format!("envs = 4\n{table}[task]\npush = false\n")).unwrap();
    let every = eval_every.to_string();
    run_ok(
        lift()
            .args(["pretrain", "--algo", algo, "--task", "t1-lowdim-joystick", "--preset", preset])
            .args(["--steps", "64", "--eval-every", &every, "--eval-envs", "4", "--eval-speed", "1.0"])
            .args(["--checkpoint-every", &every, "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&r),
    );
    let m = metrics(&r);
    assert_eq!(m.len() as u64, 64 / per, "one line per iteration");
    for (i, x) in m.iter().enumerate() {
        let i = i as u64;
        assert_eq!((x["iteration"].as_u64(), x["env_steps"].as_u64()), (Some(i), Some(per * (i + 1))));
        assert!(x["losses"].as_object().unwrap().values().all(|v| v.as_f64().unwrap().is_finite()), "{x}");
        if (i + 1) % eval_every == 0 {
            assert!(x["eval"]["mean_length"].as_f64().unwrap() >= 1.0, "{x}");
            assert!(x["eval_fixed"]["mean_forward_speed"].as_f64().is_some(), "{x}");
        }
    }
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(r.join("config.json")).unwrap()).unwrap();
    assert_eq!(
        (config["algo"].as_str(), config["learner"]["iterations"].as_u64()),
        (Some(algo), Some(64 / per))
    );
    // Resumed to 96 steps: the new lines, the new total in the summary.
    let out = run_ok(
        lift().args(["pretrain", "--task", "t1-lowdim-joystick", "--steps", "96", "--resume"]).arg(&r),
    );
    assert_eq!(metrics(&r).len() as u64, 96 / per);
    assert_eq!(last_json(&out)["env_steps"], 96);
    finished_run_refuses_and_one_killed_before_its_final_evaluation_finishes(
        &r,
        "t1-lowdim-joystick",
        96,
        96 / per as usize,
    );
    let (ok, _, e) = run(lift()
        .args(["pretrain", "--algo", "sac", "--task", "t1-lowdim-joystick", "--steps", "128", "--resume"])
        .arg(&r));
    assert!(!ok && e.contains(&format!("a `{algo}` run")), "{e}");
    let e = last_json(&run_ok(lift().args(["eval", "--envs", "4", "--run"]).arg(&r)));
    assert_eq!((e["algo"].as_str(), e["env_steps_trained"].as_u64()), (Some(algo), Some(96)));
    assert_eq!(e["eval"]["envs"], 4);
    let onnx = dir.join("policy.onnx");
    run_ok(lift().args(["export", "--run"]).arg(&r).arg("--out").arg(&onnx));
    let cases_path = dir.join("cases.json");
    std::fs::write(&cases_path, cases(&r, 16, 5).to_string()).unwrap();
    let ort = check("check_onnx.py", &[onnx.as_os_str(), cases_path.as_os_str()]);
    assert!(ort["max_abs_diff"].as_f64().unwrap() <= 1e-5, "{ort}");
    let out = run_ok(
        lift()
            .args(["render", "--steps", "2", "--every", "2", "--size", "64x48", "--run"])
            .arg(&r)
            .arg("--out")
            .arg(dir.join("policy.gif")),
    );
    assert_eq!(last_json(&out)["frames"], 2);
    let (ok, _, e) = run(lift()
        .args(["finetune", "--method", "sac", "--target", "t1-sim-to-sim", "--policy"])
        .arg(&r)
        .arg("--out")
        .arg(dir.join("ft")));
    assert!(!ok && e.contains(&format!("a `{algo}` run")) && e.contains("--policy"), "{e}");
    let (ok, _, e) = run(lift()
        .args(["collect", "--steps", "8", "--envs", "4", "--run"])
        .arg(&r)
        .arg("--out")
        .arg(dir.join("log")));
    assert!(!ok && e.contains(&format!("a `{algo}` run")), "{e}");
}

/// A run killed between its last checkpoint and its final evaluation (here: `eval.json`
/// removed) finishes when resumed at its total: the evaluation is written and nothing trains
/// (the metrics keep their `lines`); resumed again, the finished run is refused in one line.
fn finished_run_refuses_and_one_killed_before_its_final_evaluation_finishes(
    r: &Path,
    task: &str,
    steps: usize,
    lines: usize,
) {
    let resume = || {
        let mut c = lift();
        c.args(["pretrain", "--task", task, "--steps", &steps.to_string(), "--resume"]).arg(r);
        c
    };
    let eval = r.join("eval.json");
    let before: serde_json::Value = serde_json::from_slice(&std::fs::read(&eval).unwrap()).unwrap();
    std::fs::remove_file(&eval).unwrap();
    let out = run_ok(&mut resume());
    assert_eq!(metrics(r).len(), lines, "nothing was trained");
    let after: serde_json::Value = serde_json::from_slice(&std::fs::read(&eval).unwrap()).unwrap();
    assert_eq!(after["env_steps"], steps);
    assert_eq!(last_json(&out)["env_steps"], steps);
    assert_eq!(after["updates"], before["updates"], "the checkpoint's learner, not trained further");
    assert_eq!(after["eval"]["mean_return"], before["eval"]["mean_return"], "the same policy and seed");
    let (ok, _, e) = run(&mut resume());
    assert!(!ok && e.contains("already") && e.contains("--resume") && e.lines().count() == 1, "{e}");
}

#[test]
fn a_ppo_run_resumes_and_its_policy_evaluates_exports_and_renders() {
    let table =
        "[ppo]\npolicy_hidden = [16]\nvalue_hidden = [16]\nunroll_length = 8\nminibatches = 2\nepochs = 2\n";
    host_run_end_to_end("ppo", "cpu-ppo", table, 32, 1);
}

#[test]
fn a_fasttd3_run_resumes_and_its_policy_evaluates_exports_and_renders() {
    let table =
        "[fasttd3]\nactor_hidden = [16]\ncritic_hidden = [16]\nbatch = 32\nmin_fill = 32\natoms = 11\n";
    host_run_end_to_end("fasttd3", "cpu-fasttd3", table, 4, 8);
}
