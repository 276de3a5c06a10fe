//! Input validation and resource limits (docs/reliability.md): every numeric flag refuses 0 (where
//! 0 means nothing), negative, non-numeric and absurd values with one line naming the flag, before
//! any adapter work; an impossible replay is refused before the run directory exists, with the
//! number that fits; invalid SAC settings in an override file name the file and field.

use crate::support::{lift, run, scratch};

/// `lift args…` must fail with one line on stderr containing every `needle`.
fn refused(args: &[&str], needles: &[&str]) {
    let (ok, _, err) = run(lift().args(args));
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(!ok, "{args:?} was accepted");
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
    }
}

#[test]
fn numeric_flags_refuse_zero_negative_and_absurd_values_naming_the_flag() {
    let cases: &[(&[&str], &str)] = &[
        (&["pretrain", "--task", "pendulum", "--envs", "0"], "--envs"),
        (&["pretrain", "--task", "pendulum", "--envs=-4"], "--envs"),
        (&["pretrain", "--task", "pendulum", "--envs", "99999999999"], "--envs"),
        (&["pretrain", "--task", "pendulum", "--steps", "0"], "--steps"),
        (&["pretrain", "--task", "pendulum", "--steps", "1e5"], "--steps"),
        (&["pretrain", "--task", "pendulum", "--eval-envs", "0"], "--eval-envs"),
        (&["pretrain", "--task", "pendulum", "--checkpoint-every=-1"], "--checkpoint-every"),
        (&["eval", "--run", "x", "--envs", "0"], "--envs"),
        (&["env", "rollout", "pendulum", "--steps", "0"], "--steps"),
        (&["sim", "rollout", "t1_12dof", "--envs", "0"], "--envs"),
        (&["wm", "train", "--data", "x", "--horizon", "0"], "--horizon"),
        (&["wm", "train", "--data", "x", "--max-epochs", "0"], "--max-epochs"),
        (&["wm", "eval", "--run", "x", "--data", "x", "--horizons", "1,0"], "--horizons"),
        (&["finetune", "--epochs", "0"], "--epochs"),
        (&["finetune", "--bridge-timeout", "nan"], "--bridge-timeout"),
        (&["finetune", "--bridge-timeout=-3"], "--bridge-timeout"),
        (&["bench", "sac", "--batch", "0"], "--batch"),
        (&["bench", "wm", "--hidden", "64,0"], "--hidden"),
        (&["bench", "rollout", "--starts", "0"], "--starts"),
        (&["bench", "soak", "--envs", "0"], "--envs"),
        (&["bench", "fuzz", "--seconds", "inf"], "--seconds"),
        (&["bench", "env", "t1-lowdim-joystick", "--envs", "64,0"], "--envs"),
    ];
    for (args, flag) in cases {
        refused(args, &[flag]);
    }
}

/// The fusion and autotune flags refuse values they do not know, naming the flag and the values
/// they take, before any device work.
#[test]
fn the_fusion_and_autotune_flags_name_what_they_take() {
    refused(&["--fusion", "maybe", "info"], &["--fusion", "`maybe`", "on or off"]);
    refused(&["info", "--autotune-level", "max"], &["--autotune-level", "`max`", "minimal, balanced"]);
}

#[test]
fn an_impossible_replay_or_invalid_sac_setting_is_refused_before_the_run_exists() {
    if crate::gpu!().is_none() {
        return;
    }
    let dir = scratch("flags", "memory");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    // 2^32 transitions of the pendulum in host memory (flex): 258 GB on a 24 GB machine.
    let big = write("big.toml", "[train]\nreplay_capacity = 4294967296\n");
    let out = dir.join("run");
    let args = |cfg: &std::path::Path, extra: &[&str]| {
        let mut c = lift();
        c.args(["pretrain", "--task", "pendulum", "--steps", "100", "--config"])
            .arg(cfg)
            .arg("--out")
            .arg(&out);
        c.args(extra);
        c
    };
    let (ok, _, err) = run(&mut args(&big, &["--backend", "flex"]));
    assert!(!ok && err.contains("replay_capacity 4294967296") && err.contains("at most"), "{err}");
    assert!(err.contains("host memory") && err.lines().count() == 1, "{err}");
    assert!(!out.exists(), "the run directory was created");
    // On burn's wgpu backend the limit is the adapter's largest buffer.
    let wide = write("wide.toml", "[train]\nreplay_capacity = 4294967296\n");
    let (ok, _, err) = run(&mut args(&wide, &["--backend", "wgpu"]));
    assert!(!ok && err.contains("max_") && err.contains("in one buffer") && err.contains("at most"), "{err}");
    assert!(!out.exists());
    for (text, field) in [
        ("[train.sac]\nbatch = 0\n", "sac.batch"),
        ("[train.sac]\ngamma = 1.5\n", "sac.gamma"),
        ("[train.sac]\nlr_actor = -1e-3\n", "sac.lr_actor"),
        ("[train.sac]\nactor_hidden = []\n", "sac.actor_hidden"),
        ("[train]\nreplay_capacity = 0\n", "replay_capacity"),
    ] {
        let cfg = write("bad.toml", text);
        let (ok, _, err) = run(&mut args(&cfg, &[]));
        assert!(!ok && err.contains("bad.toml") && err.contains(field), "{text}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn env_terms_names_the_file_line_and_field_of_bad_states() {
    let dir = scratch("cli-flags", "env-terms");
    std::fs::create_dir_all(&dir).unwrap();
    let model = lift::robot::RobotModel::load("t1_23dof").unwrap();
    let mut joints = vec!["root".to_string()];
    joints.extend(
        model.bodies.iter().filter(|b| b.joint != lift::robot::JointKind::Free).map(|b| b.joint_name.clone()),
    );
    let actuators: Vec<String> = model.actuated.iter().map(|&b| model.bodies[b].joint_name.clone()).collect();
    let header = serde_json::json!({ "joints": joints, "actuator_joints": actuators });
    let nu = model.nu();
    let home = model.keyframe("home").unwrap().q.clone();
    let state = |q: &[f64]| {
        serde_json::json!({
            "q": q, "v": vec![0.0; model.nv], "qacc": vec![0.0; model.nv], "actuator_force": vec![0.0; nu],
            "command": [0.0, 0.0, 0.0], "phase": [0.0, 3.14159], "air_time": [0.0, 0.0],
            "last_contact": [1.0, 1.0], "swing_peak": [0.0, 0.0],
            "last_action": vec![0.0; nu], "action": vec![0.0; nu],
        })
    };
    let write = |name: &str, lines: &[serde_json::Value]| {
        let p = dir.join(name);
        let text: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        std::fs::write(&p, text.join("\n") + "\n").unwrap();
        p.to_string_lossy().into_owned()
    };
    let out = dir.join("terms.jsonl").to_string_lossy().into_owned();
    let mut wrong = header.clone();
    wrong["joints"][2] = "Left_Elbow_Twist".into();
    let f = write("bad-joint.jsonl", &[wrong, state(&home)]);
    refused(
        &["env", "terms", "t1-joystick", "--states", &f, "--out", &out],
        &["bad-joint.jsonl:1", "Left_Elbow_Twist"],
    );
    let f = write("short-q.jsonl", &[header.clone(), state(&home), state(&home[..10])]);
    refused(
        &["env", "terms", "t1-joystick", "--states", &f, "--out", &out],
        &["short-q.jsonl:3", "q: 10 values"],
    );
    assert!(!std::path::Path::new(&out).exists(), "nothing written on bad input");

    // The home pose 0.2 rad off at the left knee: pose = 0.01 · 0.2² (the T1's knee weight),
    // joint_deviation_knee = 0.2, and the keyframe itself costs neither.
    let knee = model.bodies.iter().find(|b| b.joint_name == "Left_Knee_Pitch").unwrap().q_index;
    let mut bent = home.clone();
    bent[knee] += 0.2;
    let f = write("ok.jsonl", &[header, state(&home), state(&bent)]);
    let (ok, _, err) = run(lift().args(["env", "terms", "t1-joystick", "--states", &f, "--out", &out]));
    assert!(ok, "{err}");
    let lines: Vec<serde_json::Value> =
        std::fs::read_to_string(&out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    let t = |i: usize, k: &str| lines[i]["terms"][k].as_f64().unwrap();
    assert_eq!((t(0, "pose"), t(0, "joint_deviation_knee")), (0.0, 0.0));
    assert!((t(1, "pose") - 0.0004).abs() < 1e-12 && (t(1, "joint_deviation_knee") - 0.2).abs() < 1e-12);
    assert_eq!(lines[2]["states"], 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_storage_url_holding_a_password_is_refused_without_echoing_it_or_writing_anything() {
    let dir = scratch("flags", "sweep-secret");
    let out = dir.join("sweep");
    let space = dir.join("space.json");
    std::fs::write(
        &space,
        r#"{"train.sac.lr_actor": {"name": "FloatDistribution", "attributes": {"low": 1e-4, "high": 1e-3}}}"#,
    )
    .unwrap();
    let args = [
        "sweep",
        "--study",
        "s",
        "--storage",
        "postgresql://optuna:s3cret@db-host/optuna",
        "--space",
        space.to_str().unwrap(),
        "--task",
        "pendulum",
        "--steps",
        "100",
        "--out",
        out.to_str().unwrap(),
    ];
    refused(&args, &["--storage", "PGPASSFILE", "postgresql://optuna@db-host/"]);
    let (_, stdout, err) = run(lift().args(args));
    assert!(!err.contains("s3cret") && !stdout.contains("s3cret"), "the password was echoed: {err}");
    assert!(!out.exists(), "lift sweep wrote {} before refusing", out.display());
}

#[test]
fn a_fixed_evaluation_speed_is_checked_and_named() {
    refused(
        &["pretrain", "--task", "pendulum", "--eval-speed", "1.0"],
        &["--eval-speed", "velocity command"],
    );
    refused(&["pretrain", "--task", "t1-lowdim-joystick", "--eval-speed", "9"], &["--eval-speed", "±5 m/s"]);
}
