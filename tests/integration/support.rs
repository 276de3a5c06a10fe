//! Shared test helpers: the one GPU context of the test process, fixtures, a seeded RNG.

use std::path::PathBuf;
use std::sync::OnceLock;

use lift::gpu::GpuContext;

static CTX: OnceLock<Option<GpuContext>> = OnceLock::new();

/// Whether tests that need an adapter must fail (CI sets `LIFT_REQUIRE_ADAPTER=1`).
pub fn adapter_required() -> bool {
    std::env::var("LIFT_REQUIRE_ADAPTER").is_ok_and(|v| v == "1" || v.eq_ignore_ascii_case("true"))
}

/// The test process's GPU context (from `LIFT_ADAPTER`, default `auto`). `None` means "skip":
/// only possible when no adapter exists and `LIFT_REQUIRE_ADAPTER` is not set.
pub fn ctx() -> Option<&'static GpuContext> {
    CTX.get_or_init(|| match GpuContext::from_env() {
        Ok(c) => {
            eprintln!("lift tests run on adapter: {}", c.describe());
            Some(c)
        }
        Err(e) if adapter_required() => panic!("LIFT_REQUIRE_ADAPTER=1 but no adapter: {e}"),
        Err(e) => {
            eprintln!("SKIPPING GPU tests: {e}");
            None
        }
    })
    .as_ref()
}

/// Like [`ctx`], for use as `let Some(ctx) = gpu!() else { return };`.
#[macro_export]
macro_rules! gpu {
    () => {
        $crate::support::ctx()
    };
}

/// The world model's row step for `config`: its robot as loaded, its default simulator.
pub fn row_step(config: &lift::envs::TaskConfig) -> lift::wm::RowStep {
    let model = lift::robot::RobotModel::load(&config.robot).unwrap();
    lift::wm::RowStep::new(config, &model, &lift::envs::VecEnv::default_sim(config)).unwrap()
}

pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// Small deterministic generator (xorshift64*), uniform in [lo, hi).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1)
    }
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The `lift` binary on the CPU adapter.
pub fn lift() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_lift"));
    c.env("LIFT_ADAPTER", "cpu");
    c
}

/// A fresh scratch directory `lift-{group}-{pid}-{name}` under the temporary directory.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lift-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run a command: (success, stdout, stderr).
pub fn run(c: &mut std::process::Command) -> (bool, String, String) {
    let out = c.output().expect("run lift");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// Run a command that must succeed; its stdout.
pub fn run_ok(c: &mut std::process::Command) -> String {
    let (ok, stdout, stderr) = run(c);
    assert!(ok, "lift failed: {stderr}");
    stdout
}

/// The last line of `stdout` as JSON.
pub fn last_json(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON")
}

/// The records of a run directory's metrics.jsonl.
pub fn metrics(dir: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}
