//! The parser fuzzer in its CI form (docs/reliability.md, "Fuzzing"): `lift bench fuzz` runs every
//! target for a fixed number of seeded executions (the seeds first, then mutants) in the binary
//! that counts allocations; no target may produce a finding, every seed must be accepted (the
//! targets are wired to real parsers) and most mutants rejected. The long runs and their counts are
//! in docs/reliability.md.

use crate::support::{run, scratch};

#[test]
fn every_parser_survives_a_seeded_fuzz_corpus_without_findings() {
    let dir = scratch("fuzz", "ci");
    let (ok, stdout, stderr) = run(crate::support::lift()
        .args(["bench", "fuzz", "--execs", "600", "--seconds", "120", "--seed", "3", "--out"])
        .arg(&dir));
    assert!(ok, "findings or failure: {stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("JSON summary");
    assert_eq!(v["findings"], 0);
    assert_eq!(v["allocations_counted"], true);
    let targets = v["targets"].as_array().unwrap();
    assert_eq!(targets.len(), 11, "{stdout}");
    for t in targets {
        let name = t["target"].as_str().unwrap();
        assert_eq!(t["execs"], 600, "{name}");
        assert!(t["accepted"].as_u64().unwrap() >= 1, "{name}: no input accepted");
        assert!(t["rejected"].as_u64().unwrap() >= 100, "{name}: mutants hardly rejected");
        assert!(t["peak_alloc_bytes"].as_u64().unwrap() < 256 << 20, "{name}");
    }
    // A bad flag is one line naming it.
    let (ok, _, err) =
        run(crate::support::lift().args(["bench", "fuzz", "--targets", "nope", "--out"]).arg(&dir));
    assert!(!ok && err.contains("--targets") && err.contains("nope") && err.lines().count() == 1, "{err}");
}
