// The batch-size uniform of the world-model kernels and the imagination loader (twin of
// `wm::gpu::WmParams`).
struct WmParams {
    batch: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}
