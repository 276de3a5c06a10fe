//! File output that never leaves a half-written file in place of a previous one.

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` through `path.tmp` and a rename (atomic on one filesystem).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// Replace directory `dst` by the complete directory `tmp` (a checkpoint written beside it):
/// the old one is renamed to `dst.old` first and removed only once `tmp` is in place, so an
/// interruption leaves a complete directory under one of the two names. Errors name the path.
pub fn swap_dir(tmp: &Path, dst: &Path) -> Result<(), (std::path::PathBuf, std::io::Error)> {
    let mut name = dst.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".old");
    let old = dst.with_file_name(name);
    fn at(p: &Path) -> impl FnOnce(std::io::Error) -> (std::path::PathBuf, std::io::Error) + '_ {
        move |e| (p.to_path_buf(), e)
    }
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(at(&old))?;
    }
    if dst.exists() {
        std::fs::rename(dst, &old).map_err(at(dst))?;
    }
    std::fs::rename(tmp, dst).map_err(at(dst))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(at(&old))?;
    }
    Ok(())
}
