//! The observation layout tables (`envs::layout`) are the single source of every row: the
//! kernel's generated offsets equal the tables', the kernel writes every entry of every row, and
//! docs/tasks.md shows the same tables. (The CPU oracle writes its rows through the same tables,
//! and `env_tasks` / `env_playground` compare it with the kernel entry by entry.)

use std::collections::BTreeMap;

use lift::envs::joystick_include::task_include;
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
            let (a, p, w) = config.dims_for(model.nu());
            a + p + w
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
