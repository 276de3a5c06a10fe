//! Memory estimates checked before training allocates (docs/reliability.md, "Input validation and
//! resource limits"): the bytes a structure needs in all and in its largest single tensor, against
//! the adapter's buffer limits (burn's wgpu backend puts each tensor in one storage buffer) or the
//! host memory available (burn flex), so an impossible setting is a one-line error
//! naming the setting and the number that fits instead of an allocation failure deep inside a run.

use super::{GpuContext, TrainBackend};

/// What a structure needs: its name (the setting that sizes it), bytes in all, its largest
/// tensor (name, bytes), and the number of units (e.g. transitions) it holds.
#[derive(Clone, Debug)]
pub struct Need {
    pub setting: String,
    pub units: u64,
    pub unit: &'static str,
    pub total: u64,
    pub largest: (String, u64),
}

/// Bytes of memory the host has available now (`MemAvailable` of /proc/meminfo; None where
/// that cannot be read).
pub fn host_available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn gb(b: u64) -> String {
    format!("{:.2} GB", b as f64 / 1e9)
}

/// Check `need` against where `backend` allocates on `ctx`'s adapter.
pub fn check_fits(ctx: &GpuContext, backend: TrainBackend, need: &Need) -> Result<(), String> {
    let per_unit = need.total / need.units.max(1);
    let largest_per_unit = need.largest.1 / need.units.max(1);
    match backend {
        TrainBackend::Wgpu => {
            let l = ctx.limits();
            let (name, max) = if l.max_storage_buffer_binding_size <= l.max_buffer_size {
                ("max_storage_buffer_binding_size", l.max_storage_buffer_binding_size)
            } else {
                ("max_buffer_size", l.max_buffer_size)
            };
            if need.largest.1 > max {
                let fit = max / largest_per_unit.max(1);
                return Err(format!(
                    "{} {}: its `{}` tensor needs {} in one buffer, over this adapter's {name} of {}; at most {fit} {} fit ({} in all)",
                    need.setting,
                    need.units,
                    need.largest.0,
                    gb(need.largest.1),
                    gb(max),
                    need.unit,
                    gb(need.total)
                ));
            }
        }
        TrainBackend::Flex => {
            if let Some(avail) = host_available_bytes()
                && need.total > avail
            {
                let fit = avail / per_unit.max(1);
                return Err(format!(
                    "{} {}: needs {} of host memory, {} are available; at most {fit} {} fit",
                    need.setting,
                    need.units,
                    gb(need.total),
                    gb(avail),
                    need.unit
                ));
            }
        }
    }
    Ok(())
}
