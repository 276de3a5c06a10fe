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
