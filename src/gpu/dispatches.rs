//! Counting compute dispatches (docs/adapters.md, "Dispatch accounting"): burn's kernels through
//! cubecl's launch observer (every kernel burn issues on a cubecl device, fused kernels counted
//! once each), lift's own kernels through `ComputeKernel::dispatch`. What a benchmark reports as
//! dispatches per update or per step, so that a machine without a GPU can see what fusing the
//! operations removes.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use burn::cubecl::logging::{LaunchObservation, LaunchObserver};

/// Dispatches lift's own kernels have recorded in this process.
static LIFT_DISPATCHES: AtomicU64 = AtomicU64::new(0);

/// Called once per recorded dispatch of a lift kernel.
pub(crate) fn note_lift_dispatch() {
    LIFT_DISPATCHES.fetch_add(1, Ordering::Relaxed);
}

struct Launches(AtomicU64);

impl LaunchObserver for Launches {
    fn launched(&self, _kernel: &'static str) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }
}

/// Dispatches issued while `f` ran.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Dispatches {
    /// burn's kernel launches (cubecl).
    pub burn: u64,
    /// lift's own kernels (the simulator, the tasks, the world model's physics operation).
    pub lift: u64,
}

impl Dispatches {
    pub fn total(&self) -> u64 {
        self.burn + self.lift
    }
}

/// Run `f` and count the dispatches issued meanwhile, by any thread: the observer is
/// process-wide, so counts are exact only while nothing else in the process issues kernels (a
/// benchmark, not a test among others running in parallel).
pub fn counted<R>(f: impl FnOnce() -> R) -> (R, Dispatches) {
    let launches = Arc::new(Launches(AtomicU64::new(0)));
    let lift0 = LIFT_DISPATCHES.load(Ordering::Relaxed);
    let watching = LaunchObservation::new(launches.clone());
    let out = f();
    drop(watching);
    let lift = LIFT_DISPATCHES.load(Ordering::Relaxed) - lift0;
    (out, Dispatches { burn: launches.0.load(Ordering::Relaxed), lift })
}
