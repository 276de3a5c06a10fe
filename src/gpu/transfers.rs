//! Counting host copies of data (docs/adapters.md, "Host copies"): what the zero-copy exchange
//! between the simulator's buffers and burn's tensors must keep at zero. Counted are lift's own
//! uploads into its buffers (`GpuBuffer::from_slice`, `write_at`) and read-backs
//! (`GpuBuffer::read`, `read_range`), and every host tensor burn's wgpu backend takes in
//! (`Tensor::from_data` on a wgpu device registers one initialization with the fusion queue; the
//! fusion server's observer sees each). A kernel's parameter block (a few bytes written with
//! `queue.write_buffer`) is not a copy of rows and is not counted. cubecl offers no hook on a
//! tensor read back to the host (`into_data`); none is counted.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use burn::backend::fusion::observer::{BlockOperations, FusionObservation, FusionObserver};
use burn::backend::ir::OperationIr;
use burn::tensor::Device;

static LIFT_UPLOADS: AtomicU64 = AtomicU64::new(0);
static LIFT_READBACKS: AtomicU64 = AtomicU64::new(0);

/// Called once per upload of host data into a lift buffer.
pub(crate) fn note_upload() {
    LIFT_UPLOADS.fetch_add(1, Ordering::Relaxed);
}

/// Called once per read-back of a lift buffer to the host.
pub(crate) fn note_readback() {
    LIFT_READBACKS.fetch_add(1, Ordering::Relaxed);
}

/// Host copies made while `f` ran.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Transfers {
    /// Host tensors burn's wgpu backend took in.
    pub burn_uploads: u64,
    /// Host data written into lift's buffers.
    pub lift_uploads: u64,
    /// lift's buffers read back to the host.
    pub lift_readbacks: u64,
}

impl Transfers {
    pub fn total(&self) -> u64 {
        self.burn_uploads + self.lift_uploads + self.lift_readbacks
    }
}

struct Inits(AtomicU64);

impl FusionObserver for Inits {
    fn registered(&self, operation: &OperationIr) {
        if matches!(operation, OperationIr::Init(_)) {
            self.0.fetch_add(1, Ordering::Relaxed);
        }
    }
    fn block_starts(&self, _block: BlockOperations<'_>) {}
    fn block_ran(&self) {}
}

/// Run `f` and count the host copies made meanwhile, by any thread (process-wide, like
/// `dispatches::counted`: exact only while nothing else in the process copies). `device` is
/// synchronized before and after, so that the fusion server has seen every operation `f`
/// registered and none from before.
pub fn counted<R>(device: &Device, f: impl FnOnce() -> R) -> (R, Transfers) {
    let _ = device.sync();
    let inits = Arc::new(Inits(AtomicU64::new(0)));
    let (up0, rb0) = (LIFT_UPLOADS.load(Ordering::Relaxed), LIFT_READBACKS.load(Ordering::Relaxed));
    let watching = FusionObservation::new(inits.clone());
    let out = f();
    let _ = device.sync();
    drop(watching);
    let transfers = Transfers {
        burn_uploads: inits.0.load(Ordering::Relaxed),
        lift_uploads: LIFT_UPLOADS.load(Ordering::Relaxed) - up0,
        lift_readbacks: LIFT_READBACKS.load(Ordering::Relaxed) - rb0,
    };
    (out, transfers)
}
