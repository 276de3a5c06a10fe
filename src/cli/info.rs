//! `lift info`.

use anyhow::Result;
use serde::Serialize;

use lift::gpu::{AdapterSummary, GpuContext, TrainBackend, TrainBackendChoice};

#[derive(Serialize)]
struct Limits {
    max_storage_buffer_binding_size: u64,
    max_buffer_size: u64,
    max_storage_buffers_per_shader_stage: u32,
    max_compute_workgroup_size_x: u32,
    max_compute_invocations_per_workgroup: u32,
    max_compute_workgroups_per_dimension: u32,
    max_compute_workgroup_storage_size: u32,
}

#[derive(Serialize)]
struct Info {
    adapters: Vec<AdapterSummary>,
    chosen: AdapterSummary,
    choice: String,
    limits: Limits,
    features: Vec<String>,
    train_backend: TrainBackend,
    train_backend_shares_device: bool,
    /// burn's kernel fusion on the wgpu backend in this process (`--fusion`).
    fusion: lift::gpu::tuning::Fusion,
    /// Where autotune keeps its results between runs; null where this build keeps them in
    /// memory (built without the `tune-cache` feature).
    autotune_cache: Option<std::path::PathBuf>,
}

pub fn run(adapter: &str, json: bool) -> Result<()> {
    let ctx: GpuContext = super::context(adapter)?;
    let l = ctx.limits();
    let train = TrainBackend::resolve(TrainBackendChoice::Auto, &ctx);
    let wanted = [
        (wgpu::Features::SHADER_F64, "shader-f64"),
        (wgpu::Features::SHADER_F16, "shader-f16"),
        (wgpu::Features::SUBGROUP, "subgroup"),
        (wgpu::Features::TIMESTAMP_QUERY, "timestamp-query"),
        (wgpu::Features::SHADER_FLOAT32_ATOMIC, "shader-float32-atomic"),
    ];
    let features = wanted
        .iter()
        .filter(|(f, _)| ctx.device.features().contains(*f))
        .map(|(_, name)| name.to_string())
        .collect();
    let info = Info {
        adapters: ctx.adapters_seen.clone(),
        chosen: ctx.summary.clone(),
        choice: ctx.choice.to_string(),
        limits: Limits {
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
            max_compute_workgroup_size_x: l.max_compute_workgroup_size_x,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_compute_workgroup_storage_size: l.max_compute_workgroup_storage_size,
        },
        features,
        train_backend: train,
        train_backend_shares_device: train.shares_sim_device(),
        fusion: lift::gpu::tuning::fusion(),
        autotune_cache: lift::gpu::tuning::cache_root(),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("adapters found:");
    for a in &info.adapters {
        println!("  - {} ({}, {}, driver {} {})", a.name, a.backend, a.device_type, a.driver, a.driver_info);
    }
    let c = &info.chosen;
    println!("chosen ({}): {}", info.choice, c.name);
    println!("  backend      {}", c.backend);
    println!("  type         {}{}", c.device_type, if c.software { " (software adapter)" } else { "" });
    println!("  driver       {} {}", c.driver, c.driver_info);
    println!("limits:");
    println!("  max storage buffer binding  {} bytes", info.limits.max_storage_buffer_binding_size);
    println!("  max buffer size             {} bytes", info.limits.max_buffer_size);
    println!("  storage buffers per stage   {}", info.limits.max_storage_buffers_per_shader_stage);
    println!(
        "  workgroup size x / invocations  {} / {}",
        info.limits.max_compute_workgroup_size_x, info.limits.max_compute_invocations_per_workgroup
    );
    println!("  workgroups per dimension    {}", info.limits.max_compute_workgroups_per_dimension);
    println!("  workgroup storage           {} bytes", info.limits.max_compute_workgroup_storage_size);
    println!("features: {}", info.features.join(", "));
    println!(
        "training backend: burn {}{}",
        info.train_backend,
        if info.train_backend_shares_device {
            " (shares this device)"
        } else {
            " (CPU; sim data is copied once per batch)"
        }
    );
    let cache = match &info.autotune_cache {
        Some(dir) => format!("kept in {}", dir.display()),
        None => "kept in memory (a build without the tune-cache feature)".into(),
    };
    println!(
        "burn wgpu: fusion {}, autotune {cache}",
        if info.fusion == lift::gpu::tuning::Fusion::On { "on" } else { "off" }
    );
    Ok(())
}
