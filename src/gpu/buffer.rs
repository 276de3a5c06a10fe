//! `GpuBuffer<T>`: a fixed-length typed storage buffer.

use std::marker::PhantomData;

use bytemuck::Pod;
use wgpu::util::DeviceExt;

use super::{GpuContext, GpuError};

/// A storage buffer holding exactly `len` values of `T`, sized once at creation.
///
/// Usage is `STORAGE | COPY_SRC | COPY_DST`; readback goes through a transient staging buffer
/// (readback is a debugging and logging path, never part of the step loop).
pub struct GpuBuffer<T: Pod> {
    buffer: wgpu::Buffer,
    len: usize,
    label: String,
    _t: PhantomData<T>,
}

impl<T: Pod> std::fmt::Debug for GpuBuffer<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GpuBuffer<{}>({}, len {})", std::any::type_name::<T>(), self.label, self.len)
    }
}

const USAGE: wgpu::BufferUsages =
    wgpu::BufferUsages::STORAGE.union(wgpu::BufferUsages::COPY_SRC).union(wgpu::BufferUsages::COPY_DST);

impl<T: Pod> GpuBuffer<T> {
    /// A zero-filled buffer of `len` elements.
    pub fn zeroed(ctx: &GpuContext, label: &str, len: usize) -> Result<Self, GpuError> {
        let size = Self::checked_size(ctx, label, len)?;
        let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: USAGE,
            mapped_at_creation: false,
        });
        Ok(Self { buffer, len, label: label.to_string(), _t: PhantomData })
    }

    /// A buffer initialised with `data` (its length is fixed to `data.len()`).
    pub fn from_slice(ctx: &GpuContext, label: &str, data: &[T]) -> Result<Self, GpuError> {
        Self::checked_size(ctx, label, data.len())?;
        super::transfers::note_upload();
        let buffer = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(data),
            usage: USAGE,
        });
        Ok(Self { buffer, len: data.len(), label: label.to_string(), _t: PhantomData })
    }

    fn checked_size(ctx: &GpuContext, label: &str, len: usize) -> Result<u64, GpuError> {
        if len == 0 {
            return Err(GpuError::Buffer { label: label.into(), what: "zero length".into() });
        }
        let size = (len as u64)
            .checked_mul(size_of::<T>() as u64)
            .ok_or_else(|| GpuError::Buffer { label: label.into(), what: "size overflows".into() })?;
        let limits = ctx.device.limits();
        let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        if size > max {
            return Err(GpuError::Buffer {
                label: label.into(),
                what: format!("{size} bytes exceeds the adapter's storage-buffer limit of {max} bytes"),
            });
        }
        Ok(size)
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Size in bytes.
    pub fn byte_size(&self) -> u64 {
        (self.len * size_of::<T>()) as u64
    }

    pub fn label(&self) -> &str {
        &self.label
    }

    /// The underlying wgpu buffer (for bind groups and copies).
    pub fn raw(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// Queue a write of `data` at element `offset`. Lands before the next submit's work.
    pub fn write_at(&self, ctx: &GpuContext, offset: usize, data: &[T]) -> Result<(), GpuError> {
        if offset + data.len() > self.len {
            return Err(GpuError::Buffer {
                label: self.label.clone(),
                what: format!(
                    "write of {} elements at offset {offset} overruns its length {}",
                    data.len(),
                    self.len
                ),
            });
        }
        let bytes: &[u8] = bytemuck::cast_slice(data);
        if bytes.len() % 4 != 0 {
            return Err(GpuError::Buffer {
                label: self.label.clone(),
                what: "write size is not a multiple of 4 bytes".into(),
            });
        }
        super::transfers::note_upload();
        ctx.queue.write_buffer(&self.buffer, (offset * size_of::<T>()) as u64, bytes);
        Ok(())
    }

    /// Queue a write of the whole buffer; `data.len()` must equal `len()`.
    pub fn write(&self, ctx: &GpuContext, data: &[T]) -> Result<(), GpuError> {
        if data.len() != self.len {
            return Err(GpuError::Buffer {
                label: self.label.clone(),
                what: format!("write of {} elements into a buffer of {}", data.len(), self.len),
            });
        }
        self.write_at(ctx, 0, data)
    }

    /// Copy the buffer back to the host (submits, then blocks until the copy is done).
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<T>, GpuError> {
        read_buffer(ctx, &self.buffer, 0, self.byte_size(), &self.label)
    }

    /// Copy elements `start..start + len` back to the host (byte range 4-aligned for f32/u32).
    pub fn read_range(&self, ctx: &GpuContext, start: usize, len: usize) -> Result<Vec<T>, GpuError> {
        if len == 0 || start + len > self.len {
            return Err(GpuError::Buffer {
                label: self.label.clone(),
                what: format!("read of {start}..{} from a buffer of {}", start + len, self.len),
            });
        }
        let t = size_of::<T>() as u64;
        read_buffer(ctx, &self.buffer, start as u64 * t, len as u64 * t, &self.label)
    }
}

/// Read `size` bytes at `offset` of any COPY_SRC buffer back to the host as `T`s.
pub(crate) fn read_buffer<T: Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    offset: u64,
    size: u64,
    label: &str,
) -> Result<Vec<T>, GpuError> {
    ctx.check_lost()?;
    super::transfers::note_readback();
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("lift readback staging"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buffer, offset, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait_idle()?;
    ctx.check_lost()?;
    let err = |what: String| GpuError::Readback { label: label.to_string(), what };
    rx.recv().map_err(|e| err(e.to_string()))?.map_err(|e| err(e.to_string()))?;
    let view = staging.slice(..).get_mapped_range().map_err(|e| err(e.to_string()))?;
    let out = bytemuck::pod_collect_to_vec::<u8, T>(&view);
    drop(view);
    staging.unmap();
    Ok(out)
}

/// A uniform buffer holding `value` (writable later with `queue.write_buffer`).
pub fn uniform_buffer<T: Pod>(ctx: &GpuContext, label: &str, value: &T) -> wgpu::Buffer {
    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::bytes_of(value),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    })
}
