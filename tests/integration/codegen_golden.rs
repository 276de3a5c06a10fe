//! CPU only: the composed T1-12 step kernel (what `StepPhysics` compiles for `t1_12dof`) equals
//! its snapshot `tests/golden/t1_12dof_step.wgsl` byte for byte, and the snapshot validates with
//! naga. A change to the generator or the step shader shows up as a diff of the snapshot in
//! review; after checking it, re-bless with
//! `LIFT_BLESS=1 cargo test --release --locked --test integration -- codegen_golden`.

use std::path::PathBuf;

use lift::robot::RobotModel;
use lift::sim::kernels::StepPhysics;

const ROBOT: &str = "t1_12dof";
const REBLESS: &str = "LIFT_BLESS=1 cargo test --release --locked --test integration -- codegen_golden";

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/t1_12dof_step.wgsl")
}

fn generated() -> String {
    let model = RobotModel::load(ROBOT).unwrap();
    StepPhysics::source_for(&model).unwrap_or_else(|e| panic!("{e}"))
}

fn read_golden() -> String {
    let path = golden_path();
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; write it with `{REBLESS}`", path.display()))
}

#[test]
fn step_kernel_matches_snapshot() {
    let source = generated();
    let path = golden_path();
    if std::env::var_os("LIFT_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &source).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        eprintln!("blessed {}", path.display());
        return;
    }
    let golden = read_golden();
    if golden == source {
        return;
    }
    let (a, b): (Vec<&str>, Vec<&str>) = (golden.lines().collect(), source.lines().collect());
    let at = (0..a.len().max(b.len())).find(|&i| a.get(i) != b.get(i)).unwrap_or(a.len());
    panic!(
        "the step kernel generated for {ROBOT} differs from {} ({} vs {} lines; first difference at \
         line {}:\n  snapshot:  {}\n  generated: {})\nIf the change is intended, re-bless the snapshot \
         with `{REBLESS}` and commit it.",
        golden_path().display(),
        a.len(),
        b.len(),
        at + 1,
        a.get(at).unwrap_or(&"<end of file>"),
        b.get(at).unwrap_or(&"<end of file>"),
    );
}

#[test]
fn snapshot_validates_with_naga() {
    let module = lift::gpu::validate_wgsl("tests/golden/t1_12dof_step.wgsl", &read_golden())
        .unwrap_or_else(|e| panic!("{e}"));
    let entry = module.entry_points.iter().find(|e| e.name == StepPhysics::ENTRY);
    assert!(entry.is_some(), "the snapshot has no `{}` entry point", StepPhysics::ENTRY);
}
