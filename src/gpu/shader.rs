//! WGSL sources: every file under `shaders/` is embedded at build time; a kernel's source is its
//! file with `//!include path/to/file.wgsl` lines replaced (once each, recursively) by those files.

use std::collections::HashSet;

use super::GpuError;

include!(concat!(env!("OUT_DIR"), "/shader_files.rs"));

/// The embedded text of `shaders/<path>`.
pub fn raw(path: &str) -> Option<&'static str> {
    SHADER_FILES.iter().find(|(p, _)| *p == path).map(|(_, s)| *s)
}

/// Every embedded shader path, sorted.
pub fn all_paths() -> Vec<&'static str> {
    SHADER_FILES.iter().map(|(p, _)| *p).collect()
}

/// The composed source of `shaders/<path>`, includes resolved.
pub fn compose(path: &str) -> Result<String, GpuError> {
    compose_with(path, &|p| raw(p).map(str::to_string))
}

/// Compose with a custom file lookup (the layout test reads the files from disk with it).
pub fn compose_with(path: &str, lookup: &dyn Fn(&str) -> Option<String>) -> Result<String, GpuError> {
    let mut seen = HashSet::new();
    let mut out = String::new();
    compose_into(path, lookup, &mut seen, &mut out, &mut Vec::new())?;
    Ok(out)
}

fn compose_into(
    path: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
    seen: &mut HashSet<String>,
    out: &mut String,
    stack: &mut Vec<String>,
) -> Result<(), GpuError> {
    if stack.iter().any(|p| p == path) {
        return Err(GpuError::Shader {
            file: path.into(),
            what: format!("include cycle: {} -> {path}", stack.join(" -> ")),
        });
    }
    if !seen.insert(path.to_string()) {
        return Ok(());
    }
    let text = lookup(path).ok_or_else(|| GpuError::Shader {
        file: path.into(),
        what: match stack.last() {
            Some(parent) => format!("not found (included from {parent})"),
            None => "not found under shaders/".into(),
        },
    })?;
    stack.push(path.to_string());
    for line in text.lines() {
        if let Some(inc) = line.trim().strip_prefix("//!include ") {
            compose_into(inc.trim(), lookup, seen, out, stack)?;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    stack.pop();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn includes_resolve_once_and_cycles_fail() {
        let files = |p: &str| -> Option<String> {
            match p {
                "a.wgsl" => Some("//!include b.wgsl\n//!include c.wgsl\nfn a() {}".into()),
                "b.wgsl" => Some("//!include c.wgsl\nfn b() {}".into()),
                "c.wgsl" => Some("fn c() {}".into()),
                "x.wgsl" => Some("//!include y.wgsl".into()),
                "y.wgsl" => Some("//!include x.wgsl".into()),
                _ => None,
            }
        };
        let s = compose_with("a.wgsl", &files).unwrap();
        assert_eq!(s, "fn c() {}\nfn b() {}\nfn a() {}\n");
        let e = compose_with("x.wgsl", &files).unwrap_err().to_string();
        assert!(e.contains("include cycle"), "{e}");
        let e = compose_with("missing.wgsl", &files).unwrap_err().to_string();
        assert!(e.contains("missing.wgsl"), "{e}");
    }
}
