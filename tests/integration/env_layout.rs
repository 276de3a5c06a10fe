//! The observation layout tables (`envs::layout`) are the single source of every row: the
//! kernel's generated offsets equal the tables', the kernel writes every entry of every row, and
//! docs/tasks.md shows the same tables. (The CPU oracle writes its rows through the same tables,
//! and `env_tasks` / `env_playground` compare it with the kernel entry by entry.)

use std::collections::BTreeMap;

use lift::envs::joystick::include::task_include;
use lift::envs::layout::{layouts, markdown_for};
use lift::envs::{TaskConfig, VecEnv};
use lift::robot::RobotModel;
use lift::sim::codegen::Topology;

const TASKS: [&str; 4] = ["t1-lowdim-joystick", "t1-lowdim-sim-finetune", "t1-joystick", "g1-joystick"];

/// `const NAME: u32 = Nu;` lines of a generated include.
fn u32_constants(text: &str) -> BTreeMap<String, usize> {
    text.lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("const ")?;
            let (name, value) = rest.split_once(": u32 = ")?;
            Some((name.to_string(), value.strip_suffix("u;")?.parse().ok()?))
        })
        .collect()
}

#[test]
fn generated_offsets_are_the_layout_tables() {
    for task in TASKS {
        let config = TaskConfig::preset(task).unwrap();
        let model = RobotModel::load(&config.robot).unwrap();
        let set = lift::envs::joystick::frames(&model, &config).unwrap();
        let text = task_include(&Topology::of(&model), &config, &set, model.nu()).unwrap();
        let consts = u32_constants(&text);
        let tables = layouts(config.variant, model.nu());
        let mut base = 0;
        let mut expected = BTreeMap::new();
        for t in &tables {
            for (o, f) in t.offsets().into_iter().zip(&t.fields) {
                expected.insert(format!("{}_{}", t.row.prefix(), f.key), base + o);
            }
            expected.insert(format!("{}_DIM", t.row.prefix()), t.dim());
            base += t.dim();
        }
        let generated: BTreeMap<String, usize> = consts
            .into_iter()
            .filter(|(k, _)| ["OBS_", "PRIV_", "WM_"].iter().any(|p| k.starts_with(p)))
            .collect();
        assert_eq!(generated, expected, "{task}: generated offsets vs the layout tables");
        assert_eq!(base, {
            let d = config.dims_for(model.nu());
            d.obs + d.privileged + config.wm_dim_for(model.nu())
        });
    }
}

/// The block of docs/tasks.md between `<!-- layout:NAME -->` and `<!-- /layout -->`.
fn docs_block(docs: &str, name: &str) -> Option<String> {
    let start = format!("<!-- layout:{name} -->\n");
    let at = docs.find(&start)? + start.len();
    let end = docs[at..].find("<!-- /layout -->")?;
    Some(docs[at..at + end].to_string())
}

#[test]
fn docs_show_the_layout_tables() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/tasks.md");
    let docs = std::fs::read_to_string(&path).unwrap();
    for task in TASKS {
        let config = TaskConfig::preset(task).unwrap();
        let model = RobotModel::load(&config.robot).unwrap();
        let want = markdown_for(config.variant, model.nu());
        let got =
            docs_block(&docs, task).unwrap_or_else(|| panic!("docs/tasks.md has no layout block for {task}"));
        assert_eq!(
            got.trim(),
            want.trim(),
            "docs/tasks.md layout block of {task} differs from the table; `lift env layout {task}` prints it"
        );
    }
}

#[test]
fn kernel_writes_every_entry_of_every_row() {
    let Some(ctx) = crate::gpu!() else { return };
    const SENTINEL: f32 = 7777.0;
    for task in TASKS {
        let config = TaskConfig::preset(task).unwrap();
        let mut env = VecEnv::new(ctx, config, 8).unwrap();
        env.cur.write(ctx, &vec![SENTINEL; env.row * env.num_envs]).unwrap();
        env.reset(ctx, 3).unwrap();
        let cur = env.cur.read(ctx).unwrap();
        for (e, row) in cur.chunks(env.row).enumerate() {
            let missed: Vec<usize> = (0..env.row).filter(|&i| row[i] == SENTINEL).collect();
            assert!(missed.is_empty(), "{task} env {e}: entries {missed:?} of the record were not written");
        }
        // A step of a finished episode writes its whole final row too.
        env.final_obs.write(ctx, &vec![SENTINEL; env.row * env.num_envs]).unwrap();
        env.step(ctx, 1);
        let fin = env.final_obs.read(ctx).unwrap();
        let rdone = env.rdone.read(ctx).unwrap();
        for (e, row) in fin.chunks(env.row).enumerate() {
            let done = rdone[3 * e + 1] > 0.0 || rdone[3 * e + 2] > 0.0;
            let missed = (0..env.row).filter(|&i| row[i] == SENTINEL).count();
            assert_eq!(missed, if done { 0 } else { env.row }, "{task} env {e}: final row (done {done})");
        }
    }
}

/// The CPU oracle puts each quantity it is given at the table's offset for that key.
#[test]
fn oracle_rows_put_each_quantity_at_its_table_offset() {
    use lift::envs::Variant;
    use lift::envs::layout::normalize;
    use lift::envs::reference::{TaskInput, evaluate};
    for task in TASKS {
        let config = TaskConfig::preset(task).unwrap();
        let model = RobotModel::load(&config.robot).unwrap();
        let nu = model.nu();
        let mut q = model.keyframe(&config.keyframe).unwrap().q.clone();
        q[2] += 0.3;
        let s = TaskInput {
            q: q.clone(),
            v: vec![0.0; model.nv],
            qacc: vec![0.0; model.nv],
            tau: (0..nu).map(|k| k as f64 - 3.5).collect(),
            failed: false,
            command: [0.4, -0.2, 0.3],
            frequency: 1.25,
            phase: [0.3, 0.0],
            air_time: [0.1, 0.2],
            last_action: (0..nu).map(|k| 0.01 * k as f64).collect(),
            action: (0..nu).map(|k| -0.02 * k as f64).collect(),
            step: 3,
            last_contact: [0.0; 2],
            swing_peak: [0.0; 2],
            contact_force: Vec::new(),
        };
        let out = evaluate(&config, &model, &lift::sim::Terrain::default(), 0.02, &s);
        let [actor, privileged, wm] = layouts(config.variant, nu);
        assert_eq!(
            (out.obs.len(), out.privileged.len(), out.wm_state.len()),
            (actor.dim(), privileged.dim(), wm.dim())
        );
        let at = |l: &lift::envs::layout::Layout, row: &[f64], key: &str| -> Vec<f64> {
            let (o, f) = l.field(key).unwrap_or_else(|| panic!("{task}: no field {key}"));
            row[o..o + f.len].to_vec()
        };
        let close = |a: &[f64], b: &[f64], what: &str| {
            assert_eq!(a.len(), b.len(), "{task} {what}");
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-12, "{task} {what}: {a:?} vs {b:?}");
            }
        };
        close(&at(&actor, &out.obs, "COMMAND"), &s.command, "actor command");
        close(&at(&privileged, &out.privileged, "ACTOR_COMMAND"), &s.command, "privileged command");
        match config.variant {
            Variant::SimFinetune => {
                close(&at(&actor, &out.obs, "ACTION"), &s.action, "actor action");
                let p = (0.3 + 1.25 * 0.02) % 1.0;
                close(&at(&wm, &out.wm_state, "GAIT_PROCESS"), &[normalize(p, 0.0, 1.0)], "wm gait process");
                close(
                    &at(&wm, &out.wm_state, "GAIT_FREQUENCY"),
                    &[normalize(1.25, 1.0, 2.0)],
                    "wm frequency",
                );
                close(&at(&wm, &out.wm_state, "HEIGHT"), &[normalize(q[2], 0.0, 0.8)], "wm height");
                close(&at(&wm, &out.wm_state, "QUAT"), &q[3..7], "wm quaternion");
                close(&at(&privileged, &out.privileged, "HEIGHT"), &[normalize(q[2], 0.0, 0.8)], "height");
            }
            _ => {
                close(&at(&actor, &out.obs, "LAST_ACTION"), &s.last_action, "actor last action");
                close(&at(&privileged, &out.privileged, "TORQUE"), &s.tau, "privileged torque");
                close(&at(&privileged, &out.privileged, "HEIGHT"), &[q[2]], "privileged height");
                close(&at(&privileged, &out.privileged, "AIR_TIME"), &[0.12, 0.22], "privileged air time");
            }
        }
    }
}
