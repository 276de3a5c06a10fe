//! CPU only: the generated kernels equal their snapshots under `tests/golden/` byte for byte,
//! and each snapshot validates with naga: the composed T1-12 step kernel (what `StepPhysics`
//! compiles for `t1_12dof`) and the world model's known-physics step of
//! `t1-lowdim-sim-finetune`, forward and backward (what `wm::gpu::WmGpu` compiles). A change to a
//! generator or a shader shows up as a diff of a snapshot in review; after checking it,
//! re-bless with `LIFT_BLESS=1 cargo test --release --locked --test integration -- codegen_golden`.

use std::path::PathBuf;

use lift::robot::RobotModel;
use lift::sim::codegen::WmPass;
use lift::sim::kernels::StepPhysics;

const REBLESS: &str = "LIFT_BLESS=1 cargo test --release --locked --test integration -- codegen_golden";

/// One generated kernel and its snapshot.
struct Snapshot {
    file: &'static str,
    what: &'static str,
    entry: &'static str,
    generate: fn() -> String,
}

fn step_kernel() -> String {
    let model = RobotModel::load("t1_12dof").unwrap();
    StepPhysics::source_for(&model).unwrap_or_else(|e| panic!("{e}"))
}

fn wm_kernel(pass: WmPass) -> String {
    let step = crate::support::row_step(&lift::envs::TaskConfig::preset("t1-lowdim-sim-finetune").unwrap());
    lift::wm::gpu::WmGpu::source(&step, pass).unwrap_or_else(|e| panic!("{e}"))
}

fn wm_forward() -> String {
    wm_kernel(WmPass::Forward)
}

fn wm_backward() -> String {
    wm_kernel(WmPass::Backward)
}

const SNAPSHOTS: [Snapshot; 3] = [
    Snapshot {
        file: "t1_12dof_step.wgsl",
        what: "the step kernel generated for t1_12dof",
        entry: StepPhysics::ENTRY,
        generate: step_kernel,
    },
    Snapshot {
        file: "t1_12dof_wm_forward.wgsl",
        what: "the world model's known-physics step (forward) generated for t1-lowdim-sim-finetune",
        entry: "wm_physics_forward",
        generate: wm_forward,
    },
    Snapshot {
        file: "t1_12dof_wm_backward.wgsl",
        what: "the world model's known-physics step (backward) generated for t1-lowdim-sim-finetune",
        entry: "wm_physics_backward",
        generate: wm_backward,
    },
];

fn path(s: &Snapshot) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(s.file)
}

fn read(s: &Snapshot) -> String {
    let path = path(s);
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; write it with `{REBLESS}`", path.display()))
}

/// `s`'s generator against its snapshot (or, with `LIFT_BLESS=1`, the snapshot rewritten).
fn check(s: &Snapshot) {
    let source = (s.generate)();
    let path = path(s);
    if std::env::var_os("LIFT_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &source).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        eprintln!("blessed {}", path.display());
        return;
    }
    let golden = read(s);
    if golden == source {
        return;
    }
    let (a, b): (Vec<&str>, Vec<&str>) = (golden.lines().collect(), source.lines().collect());
    let at = (0..a.len().max(b.len())).find(|&i| a.get(i) != b.get(i)).unwrap_or(a.len());
    panic!(
        "{} differs from {} ({} vs {} lines; first difference at line {}:\n  snapshot:  {}\n  \
         generated: {})\nIf the change is intended, re-bless the snapshot with `{REBLESS}` and commit it.",
        s.what,
        path.display(),
        a.len(),
        b.len(),
        at + 1,
        a.get(at).unwrap_or(&"<end of file>"),
        b.get(at).unwrap_or(&"<end of file>"),
    );
}

#[test]
fn step_kernel_matches_snapshot() {
    check(&SNAPSHOTS[0]);
}

#[test]
fn wm_kernels_match_their_snapshots() {
    check(&SNAPSHOTS[1]);
    check(&SNAPSHOTS[2]);
}

#[test]
fn snapshot_validates_with_naga() {
    // While blessing, the other tests are writing the snapshots.
    if std::env::var_os("LIFT_BLESS").is_some_and(|v| v == "1") {
        return;
    }
    for s in &SNAPSHOTS {
        let name = format!("tests/golden/{}", s.file);
        let module = lift::gpu::validate_wgsl(&name, &read(s)).unwrap_or_else(|e| panic!("{e}"));
        let entry = module.entry_points.iter().find(|e| e.name == s.entry);
        assert!(entry.is_some(), "{name} has no `{}` entry point", s.entry);
    }
}
