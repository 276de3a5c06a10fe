//! The known-physics step as a burn operation with its own backward pass (burn's backend
//! extension): `next = step(state, action, force)` on `[batch, D]`, `[batch, nu]`, `[batch, nv]`
//! f32 tensors of normalized world-model rows, actions and residual forces (`wm::RowStep`, the
//! f64 reference, defines it). Under autodiff the backward pass is the vector–Jacobian product
//! with respect to all three inputs (`RowStep::vjp`; `M` and `b` held constant, docs/wm.md).
//!
//! Backends: the CPU backend (flex) runs the step per sample in parallel over the batch
//! (rayon), in f64 inside and f32 at the tensor boundary. The wgpu backend (burn's `Cube` on
//! the simulator's device) runs the generated WGSL kernels (`wm::gpu`) on burn's own tensor
//! buffers, with no host copy.

use std::sync::Arc;

use burn::backend::autodiff::NodeId;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::wgpu::CubeBackend;
use burn::backend::{Autodiff, AutodiffBackend, Flex, backend_extension};
use burn::tensor::{DType, Tensor, TensorData};
use rayon::prelude::*;

use super::gpu::WmGpu;

/// The cubecl tensor primitive (burn's wgpu backend under its fusion wrapper).
type CubeTensor = FloatTensor<CubeBackend>;
use super::{RowStep, WmError};
use crate::sim::codegen::WmPass;

/// What the operation steps: the row step of one task and robot, shared by reference, and its
/// compiled device kernels where the op runs on the wgpu backend.
#[derive(Clone, Debug)]
pub struct StepSpec(pub Arc<RowStep>, pub Option<Arc<WmGpu>>);

impl StepSpec {
    /// For the CPU backend.
    pub fn cpu(step: Arc<RowStep>) -> Self {
        Self(step, None)
    }

    /// With the device kernels compiled on `ctx` (the wgpu backend; the CPU backend works too).
    pub fn with_gpu(step: Arc<RowStep>, ctx: &crate::gpu::GpuContext) -> Result<Self, WmError> {
        let gpu = WmGpu::new(ctx, &step).map_err(|e| WmError::Config(format!("world-model kernels: {e}")))?;
        Ok(Self(step, Some(Arc::new(gpu))))
    }

    /// The one place the physics step is chosen for a training backend: the burn device and the
    /// step on it (the device kernels compiled on `ctx` for wgpu, the host step for flex).
    pub fn for_backend(
        step: Arc<RowStep>,
        ctx: &crate::gpu::GpuContext,
        backend: crate::gpu::TrainBackend,
    ) -> Result<(burn::tensor::Device, Self), WmError> {
        use crate::gpu::TrainBackend as B;
        match backend {
            B::Flex => Ok((burn::tensor::Device::flex(), Self::cpu(step))),
            B::Wgpu => {
                let dev = ctx
                    .burn_device()
                    .map_err(|e| WmError::Config(format!("the wgpu training device: {e}")))?;
                Ok((dev, Self::with_gpu(step, ctx)?))
            }
        }
    }
}

/// The world model's device operations. On burn's wgpu backend (`Cube`, a fused backend) both
/// are queued on the fusion server like any other operation, with their output shapes known at
/// once, and run there on the resolved cubecl tensors when the queue reaches them.
#[backend_extension(Cube, Flex, Autodiff, Fusion)]
pub trait WmOps: burn::backend::Backend {
    /// The next normalized rows (`[batch, D]`) of `state` under `action` with `force`.
    #[fusion(dtype = state, shape = state)]
    fn wm_physics_step(
        state: FloatTensor<Self>,
        action: FloatTensor<Self>,
        force: FloatTensor<Self>,
        spec: StepSpec,
    ) -> FloatTensor<Self>;

    /// `(∂L/∂state, ∂L/∂action, ∂L/∂force)` given `grad` = ∂L/∂next: the backward pass of
    /// `wm_physics_step` (not itself differentiable).
    #[fusion(meta = |state, action, force, _grad, _spec| (state.clone(), action.clone(), force.clone()))]
    fn wm_physics_step_vjp(
        state: FloatTensor<Self>,
        action: FloatTensor<Self>,
        force: FloatTensor<Self>,
        grad: FloatTensor<Self>,
        spec: StepSpec,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>);
}

/// The f32 rows of a flex tensor (contiguous copy when it is a view).
fn host_rows(t: &FlexTensor, what: &str) -> (Vec<f32>, usize, usize) {
    assert_eq!(t.dtype(), DType::F32, "world-model step: {what} must be f32");
    let shape = t.layout().shape().clone();
    assert_eq!(shape.num_dims(), 2, "world-model step: {what} must be [batch, width]");
    let (b, w) = (shape[0], shape[1]);
    let data = match t.as_slice::<f32>() {
        Some(s) => s.to_vec(),
        None => t.to_contiguous().as_slice::<f32>().expect("contiguous").to_vec(),
    };
    (data, b, w)
}

fn flex_rows(data: Vec<f32>, rows: usize, cols: usize) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(data, [rows, cols]))
}

/// Check the three inputs' widths against the spec; returns the batch size.
fn check_widths(spec: &RowStep, s: (usize, usize), a: (usize, usize), f: (usize, usize)) -> usize {
    assert!(
        s.1 == spec.state_dim()
            && a.1 == spec.action_dim()
            && f.1 == spec.force_dim()
            && s.0 == a.0
            && s.0 == f.0,
        "world-model step: inputs are [{}, {}], [{}, {}], [{}, {}]; the model needs [B, {}], [B, {}], [B, {}]",
        s.0,
        s.1,
        a.0,
        a.1,
        f.0,
        f.1,
        spec.state_dim(),
        spec.action_dim(),
        spec.force_dim()
    );
    s.0
}

fn widen(x: &[f32]) -> Vec<f64> {
    x.iter().map(|&v| v as f64).collect()
}

/// The row step of `b` rows on the host (f64 inside, f32 at the row boundary), rows in parallel:
/// the CPU backend's operation and the world model's host training path (`wm::host`). A row whose
/// mass matrix cannot be factored (non-finite input) is NaN, which the trainers' finite checks
/// catch.
pub fn step_rows(step: &RowStep, s: &[f32], a: &[f32], f: &[f32], b: usize) -> Vec<f32> {
    let (sd, ad, fd) = (step.state_dim(), step.action_dim(), step.force_dim());
    let mut out = vec![0.0f32; b * sd];
    out.par_chunks_mut(sd).enumerate().for_each(|(i, o)| {
        let r = step.forward(
            &widen(&s[i * sd..(i + 1) * sd]),
            &widen(&a[i * ad..(i + 1) * ad]),
            &widen(&f[i * fd..(i + 1) * fd]),
        );
        match r {
            Ok(next) => o.iter_mut().zip(next).for_each(|(o, x)| *o = x as f32),
            Err(_) => o.fill(f32::NAN),
        }
    });
    out
}

/// The VJP of `step_rows` given `g` = ∂L/∂next: the gradients with respect to the state rows,
/// the actions and the forces (NaN rows where the step is not defined).
pub fn vjp_rows(step: &RowStep, s: &[f32], a: &[f32], f: &[f32], g: &[f32], b: usize) -> [Vec<f32>; 3] {
    let (sd, ad, fd) = (step.state_dim(), step.action_dim(), step.force_dim());
    let per: Vec<Option<super::RowGrads>> = (0..b)
        .into_par_iter()
        .map(|i| {
            step.vjp(
                &widen(&s[i * sd..(i + 1) * sd]),
                &widen(&a[i * ad..(i + 1) * ad]),
                &widen(&f[i * fd..(i + 1) * fd]),
                &widen(&g[i * sd..(i + 1) * sd]),
            )
            .ok()
        })
        .collect();
    let gather = |width: usize, pick: &dyn Fn(&super::RowGrads) -> &Vec<f64>| {
        let mut out = vec![f32::NAN; b * width];
        for (i, p) in per.iter().enumerate() {
            if let Some(p) = p {
                for (o, x) in out[i * width..(i + 1) * width].iter_mut().zip(pick(p)) {
                    *o = *x as f32;
                }
            }
        }
        out
    };
    [gather(sd, &|p| &p.row), gather(ad, &|p| &p.action), gather(fd, &|p| &p.force)]
}

impl WmOps for Flex {
    fn wm_physics_step(
        state: FlexTensor,
        action: FlexTensor,
        force: FlexTensor,
        spec: StepSpec,
    ) -> FlexTensor {
        let step = &spec.0;
        let (s, sb, sd) = host_rows(&state, "state");
        let (a, ab, ad) = host_rows(&action, "action");
        let (f, fb, fd) = host_rows(&force, "force");
        let b = check_widths(step, (sb, sd), (ab, ad), (fb, fd));
        flex_rows(step_rows(step, &s, &a, &f, b), b, sd)
    }

    fn wm_physics_step_vjp(
        state: FlexTensor,
        action: FlexTensor,
        force: FlexTensor,
        grad: FlexTensor,
        spec: StepSpec,
    ) -> (FlexTensor, FlexTensor, FlexTensor) {
        let step = &spec.0;
        let (s, sb, sd) = host_rows(&state, "state");
        let (a, ab, ad) = host_rows(&action, "action");
        let (f, fb, fd) = host_rows(&force, "force");
        let (g, _, _) = host_rows(&grad, "gradient");
        let b = check_widths(step, (sb, sd), (ab, ad), (fb, fd));
        let [gs, ga, gf] = vjp_rows(step, &s, &a, &f, &g, b);
        (flex_rows(gs, b, sd), flex_rows(ga, b, ad), flex_rows(gf, b, fd))
    }
}

/// `gpu::with_cube_buffers` inside a backend operation, where an error can only be a panic.
fn with_cube_buffers<R>(tensors: &[&CubeTensor], f: impl FnOnce(&[wgpu::BufferBinding<'_>]) -> R) -> R {
    crate::gpu::with_cube_buffers(tensors, f).unwrap_or_else(|e| panic!("world-model step: {e}"))
}

fn cube_dims(t: &CubeTensor) -> (usize, usize) {
    let s = t.meta.shape();
    assert_eq!(s.num_dims(), 2, "world-model step: tensors must be [batch, width]");
    (s[0], s[1])
}

fn cube_empty(like: &CubeTensor, rows: usize, cols: usize) -> CubeTensor {
    <CubeBackend as burn::backend::ops::FloatTensorOps<CubeBackend>>::float_empty(
        burn::tensor::Shape::new([rows, cols]),
        &like.device,
        burn::tensor::FloatDType::F32,
    )
}

fn gpu_of(spec: &StepSpec) -> &WmGpu {
    spec.1
        .as_deref()
        .expect("world-model step on the wgpu backend needs StepSpec::with_gpu (the compiled kernels)")
}

impl WmOps for CubeBackend {
    fn wm_physics_step(
        state: CubeTensor,
        action: CubeTensor,
        force: CubeTensor,
        spec: StepSpec,
    ) -> CubeTensor {
        let b = check_widths(&spec.0, cube_dims(&state), cube_dims(&action), cube_dims(&force));
        let out = cube_empty(&state, b, spec.0.state_dim());
        with_cube_buffers(&[&state, &action, &force, &out], |buf| gpu_of(&spec).run(WmPass::Forward, b, buf));
        out
    }

    fn wm_physics_step_vjp(
        state: CubeTensor,
        action: CubeTensor,
        force: CubeTensor,
        grad: CubeTensor,
        spec: StepSpec,
    ) -> (CubeTensor, CubeTensor, CubeTensor) {
        let b = check_widths(&spec.0, cube_dims(&state), cube_dims(&action), cube_dims(&force));
        let s = &spec.0;
        let gs = cube_empty(&state, b, s.state_dim());
        let ga = cube_empty(&state, b, s.action_dim());
        let gf = cube_empty(&state, b, s.force_dim());
        with_cube_buffers(&[&state, &action, &force, &grad, &gs, &ga, &gf], |buf| {
            gpu_of(&spec).run(WmPass::Backward, b, buf)
        });
        (gs, ga, gf)
    }
}

#[derive(Debug)]
struct PhysicsStepBackward;

impl<B: WmOps> Backward<B, 3> for PhysicsStepBackward {
    type State = (NodeId, NodeId, NodeId, StepSpec);

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, checkpointer: &mut Checkpointer) {
        let [n_state, n_action, n_force] = ops.parents;
        let grad = grads.consume::<B>(&ops.node);
        let (s_id, a_id, f_id, spec) = ops.state;
        let state: FloatTensor<B> = checkpointer.retrieve_node_output(s_id);
        let action: FloatTensor<B> = checkpointer.retrieve_node_output(a_id);
        let force: FloatTensor<B> = checkpointer.retrieve_node_output(f_id);
        let (gs, ga, gf) = B::wm_physics_step_vjp(state, action, force, grad, spec);
        for (node, g) in [(n_state, gs), (n_action, ga), (n_force, gf)] {
            if let Some(node) = node {
                grads.register::<B>(node.id, g);
            }
        }
    }
}

impl<B: WmOps, C: CheckpointStrategy> WmOps for Autodiff<B, C> {
    fn wm_physics_step(
        state: FloatTensor<Self>,
        action: FloatTensor<Self>,
        force: FloatTensor<Self>,
        spec: StepSpec,
    ) -> FloatTensor<Self> {
        match PhysicsStepBackward
            .prepare::<C>([state.node(), action.node(), force.node()])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(mut prep) => {
                let ids = (prep.checkpoint(&state), prep.checkpoint(&action), prep.checkpoint(&force));
                let out = B::wm_physics_step(
                    state.into_primitive(),
                    action.into_primitive(),
                    force.into_primitive(),
                    spec.clone(),
                );
                prep.finish((ids.0, ids.1, ids.2, spec), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(B::wm_physics_step(
                state.into_primitive(),
                action.into_primitive(),
                force.into_primitive(),
                spec,
            )),
        }
    }

    fn wm_physics_step_vjp(
        state: FloatTensor<Self>,
        action: FloatTensor<Self>,
        force: FloatTensor<Self>,
        grad: FloatTensor<Self>,
        spec: StepSpec,
    ) -> (FloatTensor<Self>, FloatTensor<Self>, FloatTensor<Self>) {
        let inner = <Self as AutodiffBackend>::inner;
        let (gs, ga, gf) =
            B::wm_physics_step_vjp(inner(state), inner(action), inner(force), inner(grad), spec);
        let outer = <Self as AutodiffBackend>::from_inner;
        (outer(gs), outer(ga), outer(gf))
    }
}

/// `next = step(state, action, force)` on `[batch, D]`, `[batch, nu]`, `[batch, nv]` tensors;
/// differentiable under autodiff. Errors on a device without the operation.
pub fn physics_step(
    state: Tensor<2>,
    action: Tensor<2>,
    force: Tensor<2>,
    spec: &StepSpec,
) -> Result<Tensor<2>, WmError> {
    let on_gpu = !format!("{:?}", state.device()).to_lowercase().contains("flex");
    if on_gpu && spec.1.is_none() {
        return Err(WmError::Config(format!(
            "the world model's physics step on device {:?} needs its compiled kernels (StepSpec::with_gpu)",
            state.device()
        )));
    }
    let out = burn::backend::Dispatch::wm_physics_step(
        state.into_dispatch(),
        action.into_dispatch(),
        force.into_dispatch(),
        spec.clone(),
    );
    Ok(Tensor::from_dispatch(out))
}
