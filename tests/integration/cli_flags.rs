//! Input validation and resource limits (issue 15, item 4): every numeric flag refuses 0 (where
//! 0 means nothing), negative, non-numeric and absurd values with one line naming the flag,
//! before any adapter work; an impossible replay is refused before the run directory exists,
//! with the number that fits; invalid SAC settings in an override file name the file and field.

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
