//! Handing the process's wgpu device to burn, and the choice of burn backend for training.
//!
//! burn 0.22's tensors carry their device, so training code is written once against
//! `burn::tensor::Device` and runs on whichever backend the device names: burn's wgpu backend on
//! the very device our kernels use (a hardware GPU), or burn's CPU backend (flex)
//! when the adapter is a software rasterizer (see `docs/adapters.md` for the measurements).

use std::fmt;
use std::str::FromStr;

use burn::tensor::wgpu::WgpuSetup;
use burn::tensor::{DType, Device, Tensor};
use serde::Serialize;

use super::{GpuContext, GpuError};

/// Which burn backend trains the networks (as asked: `auto` picks by adapter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TrainBackendChoice {
    /// wgpu on a hardware GPU, flex on a software adapter.
    #[default]
    Auto,
    Wgpu,
    Flex,
}

impl FromStr for TrainBackendChoice {
    type Err = GpuError;
    fn from_str(s: &str) -> Result<Self, GpuError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "wgpu" => Ok(Self::Wgpu),
            "flex" => Ok(Self::Flex),
            other => Err(GpuError::Burn(format!(
                "training backend: unknown value `{other}` (expected auto, wgpu or flex)"
            ))),
        }
    }
}

/// The burn backend actually used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrainBackend {
    /// burn's wgpu backend on the shared device (no host copies between sim and networks).
    Wgpu,
    /// burn's pure-Rust CPU backend `flex`.
    Flex,
}

impl fmt::Display for TrainBackend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Wgpu => "wgpu",
            Self::Flex => "flex",
        })
    }
}

impl TrainBackend {
    /// What `auto` resolves to for this context.
    pub fn resolve(choice: TrainBackendChoice, ctx: &GpuContext) -> TrainBackend {
        match choice {
            TrainBackendChoice::Auto if ctx.is_software() => TrainBackend::Flex,
            TrainBackendChoice::Auto | TrainBackendChoice::Wgpu => TrainBackend::Wgpu,
            TrainBackendChoice::Flex => TrainBackend::Flex,
        }
    }

    /// Whether networks live on the same device as the simulator's buffers.
    pub fn shares_sim_device(self) -> bool {
        self == TrainBackend::Wgpu
    }
}

impl GpuContext {
    /// burn's device for this context's wgpu device and queue (registered once per context).
    pub fn burn_device(&self) -> Result<Device, GpuError> {
        if let Some(d) = self.burn.get() {
            return Ok(d.clone());
        }
        let setup = WgpuSetup {
            instance: self.instance.clone(),
            adapter: self.adapter.clone(),
            device: self.device.clone(),
            queue: self.queue.clone(),
            backend: self.summary_backend(),
        };
        let device = Device::wgpu_options()
            .setup(setup)
            .init()
            .map_err(|e| GpuError::Burn(format!("registering the shared wgpu device with burn: {e}")))?;
        Ok(self.burn.get_or_init(|| device).clone())
    }

    fn summary_backend(&self) -> wgpu::Backend {
        self.adapter.get_info().backend
    }

    /// The (non-autodiff) burn device for `backend`; call `.autodiff()` on it to train.
    pub fn train_device(&self, backend: TrainBackend) -> Result<Device, GpuError> {
        Ok(match backend {
            TrainBackend::Wgpu => self.burn_device()?,
            TrainBackend::Flex => Device::flex(),
        })
    }
}

/// Run `f` with the wgpu buffer range that holds `tensor` (a contiguous f32 tensor on burn's
/// wgpu backend): no host copy. burn's queued work is flushed first, so `f`'s own submits on the
/// shared queue run after everything burn has scheduled so far; later burn work runs after them.
/// The allocation stays pinned while `f` runs: `f` must submit what it records before returning.
/// Call it on the thread that issues the burn operations (burn's flush is per thread).
pub fn with_tensor_buffer<const D: usize, R>(
    tensor: &Tensor<D>,
    f: impl FnOnce(wgpu::BufferBinding<'_>) -> R,
) -> Result<R, GpuError> {
    with_tensor_buffers(&[tensor], |b| f(b[0].clone()))
}

/// `with_tensor_buffer` of several tensors at once: `f` gets each one's buffer range, in order,
/// after one flush of burn's queue.
///
/// burn's wgpu tensors are fused ones (`burn::backend::Cube` is `Fusion<CubeBackend>`): their
/// operations are queued on burn's fusion server and compiled into combined kernels later. Each
/// tensor is first resolved to the cubecl tensor that holds its buffer, which runs what the
/// fusion queue holds for this thread's stream (nothing is copied: the resolved tensor is the
/// queue's own handle). Resolving a clone leaves the tensor usable, so what `f` writes is what
/// burn's later operations on it read.
pub fn with_tensor_buffers<const D: usize, R>(
    tensors: &[&Tensor<D>],
    f: impl FnOnce(&[wgpu::BufferBinding<'_>]) -> R,
) -> Result<R, GpuError> {
    use burn::backend::Cube;
    use burn::backend::wgpu::CubeBackend;
    let cubes = tensors
        .iter()
        .map(|t| {
            let fused = (*t)
                .clone()
                .without_autodiff()
                .try_into_primitive::<Cube>()
                .map_err(|_| GpuError::Burn("tensor is not on a cubecl (wgpu) device".into()))?;
            let client = fused.client.clone();
            Ok(client.resolve_tensor_float::<CubeBackend>(fused))
        })
        .collect::<Result<Vec<_>, GpuError>>()?;
    let refs: Vec<_> = cubes.iter().collect();
    with_cube_buffers(&refs, f)
}

/// `with_tensor_buffer` for cubecl tensor primitives (burn's `CubeBackend`, as the world model's
/// backend operation receives them on the fusion server): `f` gets each tensor's buffer range,
/// in order, after one flush of cubecl's queue for the current stream.
pub fn with_cube_buffers<R>(
    tensors: &[&burn::backend::wgpu::CubeTensor],
    f: impl FnOnce(&[wgpu::BufferBinding<'_>]) -> R,
) -> Result<R, GpuError> {
    use burn::cubecl::wgpu::{AutoCompiler, WgpuServer};
    let mut resources = Vec::with_capacity(tensors.len());
    for t in tensors {
        if t.dtype != DType::F32 {
            return Err(GpuError::Burn(format!("tensor dtype is {:?}, f32 needed", t.dtype)));
        }
        if !t.is_contiguous() {
            return Err(GpuError::Burn("tensor is not contiguous".into()));
        }
        let r = t
            .client
            .get_resource::<WgpuServer<AutoCompiler>>(t.handle.clone())
            .map_err(|e| GpuError::Burn(format!("tensor buffer: {e:?}")))?;
        resources.push((r, (t.meta.shape().num_elements() * 4) as u64));
    }
    if let Some(t) = tensors.first() {
        t.client.flush().map_err(|e| GpuError::Burn(format!("flushing burn's queue: {e:?}")))?;
    }
    let bindings: Vec<wgpu::BufferBinding<'_>> = resources
        .iter()
        .map(|(r, bytes)| {
            let r = r.resource();
            wgpu::BufferBinding {
                buffer: &r.buffer,
                offset: r.offset,
                size: std::num::NonZeroU64::new(*bytes),
            }
        })
        .collect();
    let out = f(&bindings);
    drop(resources);
    Ok(out)
}
