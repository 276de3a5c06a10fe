//! Transition logs as world-model data: a log written by `rl::translog` reads back exactly, windows
//! follow one env's consecutive transitions with the loss mask (docs/wm.md, "Training data"),
//! non-finite rows are skipped and counted, and a mangled log (wrong task, wrong sizes, missing
//! field, truncated chunk) is an error naming the file and the field.

use std::path::Path;

use lift::rl::translog::TransitionLog;
use lift::wm::data::open_log;

const ENVS: usize = 3;

/// A log of `steps` batched steps of 3 envs, state 4, action 2; env 1 ends an episode at step 2;
/// the row of env 2 at step 4 holds a NaN.
fn write_log(dir: &Path, task: &str, steps: usize) {
    let fields = [
        ("privileged", 1),
        ("wm_state", 4),
        ("action", 2),
        ("next_privileged", 1),
        ("next_wm_state", 4),
        ("reward", 1),
        ("terminated", 1),
        ("truncated", 1),
    ];
    let meta = serde_json::json!({ "task": task, "envs": ENVS });
    let mut log = TransitionLog::create(dir, &fields, 5, meta).unwrap();
    for t in 0..steps {
        let mut cols: Vec<Vec<f32>> = vec![Vec::new(); fields.len()];
        for e in 0..ENVS {
            let x = (10 * t + e) as f32;
            cols[0].push(0.0);
            cols[1].extend([x, x + 0.1, x + 0.2, if t == 4 && e == 2 { f32::NAN } else { x + 0.3 }]);
            cols[2].extend([x, -x]);
            cols[3].push(0.0);
            cols[4].extend([x + 10.0; 4]);
            cols[5].push(1.0);
            cols[6].push(if t == 2 && e == 1 { 1.0 } else { 0.0 });
            cols[7].push(0.0);
        }
        let refs: Vec<&[f32]> = cols.iter().map(Vec::as_slice).collect();
        log.push(ENVS, &refs).unwrap();
    }
    log.finish().unwrap();
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("lift-wm-data-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_log_reads_back_with_windows_masks_and_nonfinite_rows_counted() {
    let dir = tmp("ok");
    write_log(&dir, "t1-lowdim-sim-finetune", 6);
    let log = open_log(&dir, "t1-lowdim-sim-finetune", 4, 2).unwrap();
    assert_eq!((log.rows, log.envs), (18, ENVS));
    assert!(log.chunks.len() >= 3, "5-row chunks: {:?}", log.chunks);
    let t = log.read_all().unwrap();
    assert_eq!(t.rows(), 18);
    // Row of env 1 at step 2: its values as written.
    let r = 2 * ENVS + 1;
    assert_eq!(t.state_row(r), &[21.0, 21.1, 21.2, 21.3]);
    assert_eq!(t.action_row(r), &[21.0, -21.0]);
    assert_eq!(t.next_state_row(r), &[31.0; 4]);
    assert!(t.done[r] && !t.done[r - 1]);
    assert_eq!(t.nonfinite_rows(), 1);
    let w = t.windows(3);
    // Env 1 from step 0: steps 0, 1 trained, step 2 ended the episode.
    let env1 = w.iter().find(|w| w.start == 1).unwrap();
    assert_eq!(env1.mask, vec![1.0, 1.0, 0.0]);
    // Env 2 from step 2: steps 2, 3, then the NaN row at step 4 stops it.
    let env2 = w.iter().find(|w| w.start == 2 * ENVS + 2).unwrap();
    assert_eq!(env2.mask, vec![1.0, 1.0, 0.0]);
    // The NaN row starts no window, nor does the episode-ending transition.
    assert!(w.iter().all(|w| w.start != 4 * ENVS + 2 && w.start != r));
    // A window reaching past the data is masked there (env 0 from step 5).
    assert_eq!(w.iter().find(|w| w.start == 5 * ENVS).unwrap().mask, vec![1.0, 0.0, 0.0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mangled_logs_are_errors_naming_the_file_and_field() {
    let dir = tmp("bad");
    write_log(&dir, "t1-lowdim-sim-finetune", 4);
    let e = open_log(&dir, "g1-joystick", 4, 2).unwrap_err().to_string();
    assert!(e.contains("manifest.json") && e.contains("meta.task") && e.contains("g1-joystick"), "{e}");
    let e = open_log(&dir, "t1-lowdim-sim-finetune", 57, 2).unwrap_err().to_string();
    assert!(e.contains("manifest.json") && e.contains("wm_state") && e.contains("57"), "{e}");
    let e = open_log(&dir, "t1-lowdim-sim-finetune", 4, 12).unwrap_err().to_string();
    assert!(e.contains("`action`") && e.contains("12"), "{e}");
    // A missing field.
    let manifest = dir.join("manifest.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["fields"].as_array_mut().unwrap().retain(|f| f["name"] != "next_wm_state");
    std::fs::write(&manifest, serde_json::to_string(&m).unwrap()).unwrap();
    let e = open_log(&dir, "t1-lowdim-sim-finetune", 4, 2).unwrap_err().to_string();
    assert!(e.contains("manifest.json") && e.contains("next_wm_state"), "{e}");
    std::fs::write(&manifest, &text).unwrap();
    // A truncated chunk file.
    let log = open_log(&dir, "t1-lowdim-sim-finetune", 4, 2).unwrap();
    let npy = dir.join(&log.chunks[1].0).join("action.npy");
    let bytes = std::fs::read(&npy).unwrap();
    std::fs::write(&npy, &bytes[..bytes.len() - 3]).unwrap();
    let e = log.read_all().unwrap_err().to_string();
    assert!(e.contains(&format!("{}/action.npy", log.chunks[1].0)) && e.contains("truncated"), "{e}");
    // Not a log at all.
    let e = open_log(&dir.join("nowhere"), "t1-lowdim-sim-finetune", 4, 2).unwrap_err().to_string();
    assert!(e.contains("nowhere/manifest.json"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
