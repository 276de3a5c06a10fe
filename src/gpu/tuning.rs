//! burn's kernel fusion and autotune on the wgpu backend (docs/adapters.md, "Fusion and
//! autotune").
//!
//! This build always has both: every burn tensor on a cubecl (wgpu) device is a fused tensor,
//! whose operations are queued and compiled into combined kernels, and matrix products and
//! reductions pick their kernel by timing the candidates on first use of each shape. What can be
//! chosen, once per process and before the first tensor operation on that device:
//! - whether the fusers run (`Fusion::Off` removes them, so every operation is its own launch
//!   through the same queue: the unfused comparison on the same build);
//! - how hard autotune searches, and where its results are kept between runs.
//!
//! burn's CPU backend (flex) is not affected by either.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use burn::cubecl::config::{CubeClRuntimeConfig, RuntimeConfig, autotune::AutotuneLevel, cache::CacheConfig};

use super::GpuError;

fn tuning(what: &'static str, why: String) -> GpuError {
    GpuError::Tuning { what, why }
}

/// Whether burn's fusers combine operations into kernels (`On`, the default) or every
/// operation is launched alone (`Off`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Fusion {
    #[default]
    On,
    Off,
}

impl std::str::FromStr for Fusion {
    type Err = GpuError;
    fn from_str(s: &str) -> Result<Self, GpuError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "on" => Ok(Self::On),
            "off" => Ok(Self::Off),
            other => Err(tuning("fusion", format!("unknown value `{other}` (expected on or off)"))),
        }
    }
}

/// How much autotune searches (cubecl's levels; `Balanced` is its default).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TuneLevel {
    Minimal,
    Balanced,
    Extensive,
    Full,
}

impl std::str::FromStr for TuneLevel {
    type Err = GpuError;
    fn from_str(s: &str) -> Result<Self, GpuError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "minimal" => Ok(Self::Minimal),
            "balanced" => Ok(Self::Balanced),
            "extensive" => Ok(Self::Extensive),
            "full" => Ok(Self::Full),
            other => Err(tuning(
                "autotune level",
                format!("unknown value `{other}` (expected minimal, balanced, extensive or full)"),
            )),
        }
    }
}

/// The process's fusion and autotune settings. `None` fields keep what cubecl reads from a
/// `cubecl.toml` (or `burn.toml`'s `[cubecl]`) in the working directory or above it, then from
/// its `CUBECL_*` environment variables, then its defaults.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct TuneSettings {
    pub fusion: Fusion,
    pub level: Option<TuneLevel>,
    /// The directory autotune's results are kept in between runs (cubecl's environment store).
    /// Without it: the `target/environment` directory of the outermost Cargo project above the
    /// working directory, else the user's cache directory (`~/.cache/cubecl` on Linux). Only a
    /// build with the `tune-cache` feature writes anything there; other builds keep results in
    /// memory for the process.
    pub cache_dir: Option<PathBuf>,
}

/// Set once `configure` has removed the fusers.
static FUSION_OFF: AtomicBool = AtomicBool::new(false);

/// Whether burn's fusers run in this process.
pub fn fusion() -> Fusion {
    if FUSION_OFF.load(Ordering::Relaxed) { Fusion::Off } else { Fusion::On }
}

/// Whether this build keeps autotune results on disk (the `tune-cache` feature).
pub const TUNE_CACHE_ON_DISK: bool = cfg!(feature = "tune-cache");

/// Apply `settings` to this process. Call it before the first tensor operation on a wgpu
/// device (the CLI does, first thing); an error says which part could no longer be applied.
pub fn configure(settings: &TuneSettings) -> Result<(), GpuError> {
    if settings.fusion == Fusion::Off {
        for name in burn_cubecl::fusion::BUILTIN_NAMES {
            burn_cubecl::fusion::remove(name).map_err(|e| tuning("turning fusion off", e.to_string()))?;
        }
        FUSION_OFF.store(true, Ordering::Relaxed);
    }
    if settings.level.is_none() && settings.cache_dir.is_none() {
        return Ok(());
    }
    let mut config = CubeClRuntimeConfig::from_current_dir().override_from_env();
    if let Some(level) = settings.level {
        config.autotune.level = match level {
            TuneLevel::Minimal => AutotuneLevel::Minimal,
            TuneLevel::Balanced => AutotuneLevel::Balanced,
            TuneLevel::Extensive => AutotuneLevel::Extensive,
            TuneLevel::Full => AutotuneLevel::Full,
        };
    }
    if let Some(dir) = &settings.cache_dir {
        std::fs::create_dir_all(dir).map_err(|e| {
            tuning("autotune cache directory", format!("{}: cannot create it: {e}", dir.display()))
        })?;
        config.environment.path = CacheConfig::Directory(dir.clone());
    }
    if CubeClRuntimeConfig::try_set(config) {
        Ok(())
    } else {
        Err(tuning(
            "autotune settings",
            "cubecl's configuration was already read (set them before the first tensor operation)".into(),
        ))
    }
}

/// Where autotune keeps its results in this process (after `configure`, or cubecl's own
/// choice), or `None` when this build keeps them in memory only.
pub fn cache_root() -> Option<PathBuf> {
    TUNE_CACHE_ON_DISK.then(|| CubeClRuntimeConfig::get().environment.path.root())
}
