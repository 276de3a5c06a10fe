// What both world-model step kernels share (physics_forward.wgsl, physics_backward.wgsl): the
// helpers, the batch-size uniform and the bindings of the model and the step's three inputs.
// Bindings (group 0), tensors row-major [batch, width]; the tensor bindings are read_write
// because burn pools tensors in shared buffers (one buffer may hold an input and an output):
//   0 params    uniform  WmParams
//   1 bodies    storage read  array<BodyParams>  the model (nominal)
//   2 state_in  storage rw    array<f32>  [batch, D] normalized world-model rows
//   3 action_in storage rw    array<f32>  [batch, NU]
//   4 force_in  storage rw    array<f32>  [batch, NV] residual generalized forces
//!include common/quat.wgsl
//!include common/model_types.wgsl
//!include common/spatial.wgsl
//!include wm/vjp.wgsl

//!include wm/params.wgsl

@group(0) @binding(0) var<uniform> params: WmParams;
@group(0) @binding(1) var<storage, read> bodies: array<BodyParams>;
@group(0) @binding(2) var<storage, read_write> state_in: array<f32>;
@group(0) @binding(3) var<storage, read_write> action_in: array<f32>;
@group(0) @binding(4) var<storage, read_write> force_in: array<f32>;
