//! CPU-only: the library's layering as `src/lib.rs` states it. Its table names, for each
//! top-level module, the modules it may use; every `crate::<module>` path in the module's code
//! (comments aside) must be one of them, and the table itself must order the modules (no
//! cycle), so that a new edge upward fails here instead of drifting in.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// (module, the modules its row allows) from lib.rs's `//! | `m` | `a`, `b` |` rows.
fn table() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let names =
        |cell: &str| -> BTreeSet<String> { cell.split('`').skip(1).step_by(2).map(str::to_string).collect() };
    let mut rows = BTreeMap::new();
    for line in text.lines().filter_map(|l| l.strip_prefix("//! |")) {
        let cells: Vec<&str> = line.split('|').collect();
        if cells.len() < 2 || !cells[0].trim().starts_with('`') {
            continue;
        }
        let module = names(cells[0]).into_iter().next().unwrap();
        assert!(rows.insert(module.clone(), names(cells[1])).is_none(), "lib.rs: `{module}` has two rows");
    }
    assert!(rows.len() >= 10, "lib.rs's layer table not found ({} rows)", rows.len());
    rows
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// (module, the modules its code names through `crate::`) for every top-level module of the
/// library (the binary's `main.rs` and `cli/` use the library from outside, as `lift::`).
fn edges() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src()).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if matches!(top.as_str(), "lib" | "main" | "cli") {
            continue;
        }
        let uses = out.entry(top.clone()).or_default();
        for line in std::fs::read_to_string(&f).unwrap().lines() {
            let code = line.split("//").next().unwrap();
            for (i, _) in code.match_indices("crate::") {
                let name: String =
                    code[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                // The crate-root macro `gpu_struct!` is the `gpu` module's.
                let name = if name == "gpu_struct" { "gpu".to_string() } else { name };
                if name != top {
                    uses.insert(name);
                }
            }
        }
    }
    out
}

#[test]
fn every_crate_path_follows_the_layer_table_of_lib_rs() {
    let (table, edges) = (table(), edges());
    let mut wrong = Vec::new();
    for (module, uses) in &edges {
        let Some(allowed) = table.get(module) else {
            wrong.push(format!("`{module}` has no row in lib.rs's layer table"));
            continue;
        };
        for u in uses.difference(allowed) {
            wrong.push(format!("`{module}` uses `crate::{u}`, which its row does not allow"));
        }
    }
    for module in table.keys().filter(|m| !edges.contains_key(*m)) {
        wrong.push(format!("lib.rs's table has a row for `{module}`, which is not a module of src/"));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_layer_table_has_no_cycle() {
    let table = table();
    // Kahn's algorithm: repeatedly remove the modules whose allowed modules are all removed.
    let mut left = table.clone();
    while !left.is_empty() {
        let ready: Vec<String> = left
            .iter()
            .filter(|(_, uses)| uses.iter().all(|u| !left.contains_key(u)))
            .map(|(m, _)| m.clone())
            .collect();
        assert!(
            !ready.is_empty(),
            "lib.rs's layer table has a cycle among {:?}",
            left.keys().collect::<Vec<_>>()
        );
        for m in ready {
            left.remove(&m);
        }
    }
    for (m, uses) in &table {
        for u in uses {
            assert!(table.contains_key(u), "`{m}` may use `{u}`, which has no row");
        }
    }
}
