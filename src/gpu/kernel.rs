//! `ComputeKernel`: one compute pipeline with its explicit bind-group layout, built once.

use super::{GpuContext, GpuError, shader};

/// The kind of one binding of a kernel's group 0, in binding order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    /// `var<storage, read>`
    ReadOnly,
    /// `var<storage, read_write>`
    ReadWrite,
    /// `var<uniform>`
    Uniform,
}

/// A compute pipeline plus the layout of its single bind group (group 0).
///
/// Host-side kernels (`src/**/kernels/x.rs`) own one of these, build their bind groups once at
/// creation, and only dispatch in the step loop.
pub struct ComputeKernel {
    pub pipeline: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
    bindings: Vec<Binding>,
    name: String,
}

impl ComputeKernel {
    /// Compile `shaders/<shader_path>` (includes resolved) and build the pipeline for `entry`.
    pub fn new(
        ctx: &GpuContext,
        shader_path: &str,
        entry: &str,
        bindings: &[Binding],
    ) -> Result<Self, GpuError> {
        let source = shader::compose(shader_path)?;
        Self::from_source(ctx, shader_path, &source, entry, bindings)
    }

    /// Build from an already composed WGSL source; `name` is used in labels and errors.
    pub fn from_source(
        ctx: &GpuContext,
        name: &str,
        source: &str,
        entry: &str,
        bindings: &[Binding],
    ) -> Result<Self, GpuError> {
        // Validate with naga first so a bad shader is a clear error naming the file rather than
        // a device-lost panic deep inside wgpu.
        validate_wgsl(name, source)?;
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(name),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupLayoutEntry {
                binding: i as u32,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: match b {
                        Binding::ReadOnly => wgpu::BufferBindingType::Storage { read_only: true },
                        Binding::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                        Binding::Uniform => wgpu::BufferBindingType::Uniform,
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(name),
            entries: &entries,
        });
        let pipeline_layout = ctx.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(name),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(Self { pipeline, layout, bindings: bindings.to_vec(), name: name.to_string() })
    }

    /// A bind group over `buffers` (whole buffers, in binding order). Build once, reuse.
    pub fn bind_group(
        &self,
        ctx: &GpuContext,
        buffers: &[&wgpu::Buffer],
    ) -> Result<wgpu::BindGroup, GpuError> {
        let ranges: Vec<wgpu::BufferBinding<'_>> =
            buffers.iter().map(|b| b.as_entire_buffer_binding()).collect();
        self.bind_group_ranges(ctx, &ranges)
    }

    /// A bind group over explicit buffer ranges (e.g. a burn tensor's slice of a pooled buffer).
    pub fn bind_group_ranges(
        &self,
        ctx: &GpuContext,
        ranges: &[wgpu::BufferBinding<'_>],
    ) -> Result<wgpu::BindGroup, GpuError> {
        if ranges.len() != self.bindings.len() {
            return Err(GpuError::Shader {
                file: self.name.clone(),
                what: format!("bind group needs {} buffers, got {}", self.bindings.len(), ranges.len()),
            });
        }
        let entries: Vec<wgpu::BindGroupEntry> = ranges
            .iter()
            .enumerate()
            .map(|(i, r)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: wgpu::BindingResource::Buffer(r.clone()),
            })
            .collect();
        Ok(ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&self.name),
            layout: &self.layout,
            entries: &entries,
        }))
    }

    /// Record one dispatch of `groups` workgroups (x only) into `pass`.
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, group: &wgpu::BindGroup, groups: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(groups, 1, 1);
        super::dispatches::note_lift_dispatch();
    }
}

/// Workgroups needed to cover `n` invocations with `workgroup_size` each.
pub fn workgroups_for(n: usize, workgroup_size: u32) -> u32 {
    n.div_ceil(workgroup_size as usize) as u32
}

/// Parse and validate WGSL with naga; the error names `name`, line and message.
pub fn validate_wgsl(name: &str, source: &str) -> Result<naga::Module, GpuError> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| GpuError::Shader {
        file: name.into(),
        what: e.emit_to_string_with_path(source, name),
    })?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| GpuError::Shader {
            file: name.into(),
            what: e.emit_to_string_with_path(source, name),
        })?;
    Ok(module)
}
