//! Structured mutation fuzzing of every parser a user feeds (docs/reliability.md, "Fuzzing"): URDF,
//! robot sidecar TOML, override TOML, target TOML, a run's `config.json`, the three checkpoint
//! `state.json` records, the transition-log manifest, `.npy` files and the states JSON of
//! `lift model dynamics`. `cargo fuzz` (libFuzzer) needs nightly instrumentation and crates that
//! are not in this project's lock file, so this is an in-process fuzzer without coverage feedback:
//! seeded, deterministic mutations of a seed corpus (real files of the project) that know the
//! inputs are text with numbers, names and brackets, and a corpus that grows with mutants the
//! parser accepted (they reach the checks behind the syntax).
//!
//! Every input goes through the same entry point a user's file does (the file is written into
//! a scratch directory first). An execution is a finding when the parser panics, when its error
//! is not one line or does not name the file, when it takes longer than `SLOW`, or when it
//! allocates more than `ALLOC_LIMIT` bytes at once (measured by `CountingAlloc` where the
//! binary installs it as its global allocator; `lift` does).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// An execution slower than this is a finding (a parser must never hang on a small file).
pub const SLOW: Duration = Duration::from_secs(2);
/// Live heap growth during one execution above this is a finding (unbounded allocation).
pub const ALLOC_LIMIT: usize = 256 << 20;
/// Inputs longer than this are cut (the largest seed is the G1 URDF, about 60 KB).
const MAX_INPUT: usize = 256 << 10;

static TRACKING: AtomicBool = AtomicBool::new(false);
static INSTALLED: AtomicBool = AtomicBool::new(false);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting live bytes and their peak while a fuzz execution runs (one
/// relaxed load per allocation otherwise). Install with
/// `#[global_allocator] static A: lift::qa::fuzz::CountingAlloc = lift::qa::fuzz::CountingAlloc;`.
pub struct CountingAlloc;

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if TRACKING.load(Ordering::Relaxed) && !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if TRACKING.load(Ordering::Relaxed) {
            // Saturating: blocks allocated before tracking started are freed during it.
            let _ = LIVE.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |v| {
                Some(v.saturating_sub(layout.size()))
            });
        }
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if TRACKING.load(Ordering::Relaxed) && !p.is_null() {
            if new_size >= layout.size() {
                let now =
                    LIVE.fetch_add(new_size - layout.size(), Ordering::Relaxed) + new_size - layout.size();
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                let d = layout.size() - new_size;
                let _ =
                    LIVE.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |v| Some(v.saturating_sub(d)));
            }
        }
        p
    }
}

/// Whether the running binary counts allocations (`CountingAlloc` installed): a 1 MiB probe.
pub fn allocations_tracked() -> bool {
    if INSTALLED.load(Ordering::Relaxed) {
        return true;
    }
    TRACKING.store(true, Ordering::SeqCst);
    LIVE.store(0, Ordering::SeqCst);
    PEAK.store(0, Ordering::SeqCst);
    let v = std::hint::black_box(vec![1u8; 1 << 20]);
    drop(v);
    TRACKING.store(false, Ordering::SeqCst);
    let seen = PEAK.load(Ordering::SeqCst) >= 1 << 20;
    INSTALLED.store(seen, Ordering::Relaxed);
    seen
}

/// SplitMix64: the mutator's generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
}

/// Numbers that break parsers and the checks behind them.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "0.5",
    "-0.5",
    "1e308",
    "-1e308",
    "1e-320",
    "3.5e38",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "1e9",
    "65536",
    "1.0e+",
];
/// Characters of the formats' structure.
const STRUCTURE: &[u8] = b"[]{}()\"'=,:;<>/\\\n#.-+ \t\0";

fn is_word(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

fn is_num(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')
}

/// Spans [start, end) of maximal runs where `f` holds.
fn spans(x: &[u8], f: impl Fn(u8) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < x.len() {
        if f(x[i]) {
            let s = i;
            while i < x.len() && f(x[i]) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The mutator: byte- and token-level edits, with a dictionary of the seeds' words.
struct Mutator {
    rng: Rng,
    dict: Vec<Vec<u8>>,
}

impl Mutator {
    fn new(seed: u64, seeds: &[Vec<u8>]) -> Self {
        let mut dict: Vec<Vec<u8>> = Vec::new();
        for s in seeds {
            for (a, b) in spans(s, is_word) {
                if b - a >= 2 && b - a <= 40 {
                    dict.push(s[a..b].to_vec());
                }
            }
        }
        dict.sort();
        dict.dedup();
        dict.extend(NUMBERS.iter().map(|n| n.as_bytes().to_vec()));
        Self { rng: Rng(seed ^ 0x5EED_F022), dict }
    }

    fn token(&mut self) -> Vec<u8> {
        self.dict[self.rng.below(self.dict.len())].clone()
    }

    /// One to four edits of `x`; `other` is another corpus entry (splicing).
    fn mutate(&mut self, x: &[u8], other: &[u8]) -> Vec<u8> {
        let mut y = x.to_vec();
        for _ in 0..1 + self.rng.below(4) {
            let n = y.len();
            let at = self.rng.below(n + 1);
            match self.rng.below(11) {
                0 if n > 0 => {
                    let i = self.rng.below(n);
                    y[i] ^= 1 << self.rng.below(8);
                }
                1 if n > 0 => {
                    let i = self.rng.below(n);
                    y[i] = if self.rng.below(2) == 0 {
                        32 + self.rng.below(95) as u8
                    } else {
                        self.rng.below(256) as u8
                    };
                }
                2 if n > 0 => {
                    let len = 1 + self.rng.below((n / 4).clamp(1, 64));
                    let s = self.rng.below(n);
                    y.drain(s..(s + len).min(n));
                }
                3 if n > 0 => {
                    let len = 1 + self.rng.below(n.min(256));
                    let s = self.rng.below(n - len + 1);
                    let piece = y[s..s + len].to_vec();
                    y.splice(at..at, piece);
                }
                4 => {
                    let t = self.token();
                    y.splice(at..at, t);
                }
                5 => {
                    let nums = spans(&y, is_num);
                    if !nums.is_empty() {
                        let (a, b) = nums[self.rng.below(nums.len())];
                        let v = NUMBERS[self.rng.below(NUMBERS.len())].as_bytes().to_vec();
                        y.splice(a..b, v);
                    }
                }
                6 => {
                    let words = spans(&y, is_word);
                    if !words.is_empty() {
                        let (a, b) = words[self.rng.below(words.len())];
                        let t = self.token();
                        y.splice(a..b, t);
                    }
                }
                7 if n > 0 => y.truncate(self.rng.below(n)),
                8 if !other.is_empty() => {
                    let cut = self.rng.below(other.len());
                    y.truncate(at);
                    y.extend_from_slice(&other[cut..]);
                }
                9 => {
                    let c = STRUCTURE[self.rng.below(STRUCTURE.len())];
                    y.insert(at, c);
                }
                _ => {
                    // A line repeated (lists and tables grow; duplicate keys).
                    let lines = spans(&y, |b| b != b'\n');
                    if !lines.is_empty() {
                        let (a, b) = lines[self.rng.below(lines.len())];
                        let mut piece = y[a..b].to_vec();
                        piece.push(b'\n');
                        let to = (b + 1).min(y.len());
                        y.splice(to..to, piece);
                    }
                }
            }
        }
        y.truncate(MAX_INPUT);
        y
    }
}

/// One parser under test: its seed inputs and how an input reaches it.
pub struct Target {
    pub name: &'static str,
    /// What the target feeds (for the report).
    pub what: &'static str,
    pub seeds: Vec<Vec<u8>>,
    /// The file name the input is written as; errors must name it.
    pub file: &'static str,
    /// Feed `input` (written to `path` already) to the parser; its error text.
    run: Box<dyn Fn(&Path) -> Result<(), String>>,
}

/// Why an execution is a finding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    Panic,
    MultiLineError,
    ErrorWithoutFile,
    Slow,
    Allocation,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Finding {
    pub kind: Kind,
    pub message: String,
    #[serde(skip)]
    pub input: Vec<u8>,
}

/// What fuzzing one target did.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    pub target: String,
    pub execs: usize,
    pub accepted: usize,
    pub rejected: usize,
    pub findings: usize,
    pub corpus: usize,
    pub seconds: f64,
    pub slowest_ms: f64,
    /// Largest live heap growth of one execution (None where allocations are not counted).
    pub peak_alloc_bytes: Option<usize>,
    /// The first findings of each kind.
    pub examples: Vec<Finding>,
}

/// How long to fuzz one target.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub execs: usize,
    pub seconds: f64,
}

thread_local! {
    static CAPTURE: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` with panics caught and their message captured instead of printed (on this thread;
/// other threads' panics print as before).
fn catching<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    CAPTURE.with(|c| *c.borrow_mut() = Some(String::new()));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    let msg = CAPTURE.with(|c| c.borrow_mut().take()).unwrap_or_default();
    r.map_err(|_| msg)
}

fn install_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let captured = CAPTURE.with(|c| {
                let mut c = c.borrow_mut();
                match c.as_mut() {
                    Some(s) => {
                        *s = info.to_string();
                        true
                    }
                    None => false,
                }
            });
            if !captured {
                previous(info);
            }
        }));
    });
}

/// Fuzz `target` for `budget` (whichever of its limits comes first) from `seed`, writing inputs
/// under `scratch`.
pub fn fuzz(target: &Target, budget: Budget, seed: u64, scratch: &Path) -> Report {
    install_hook();
    let tracked = allocations_tracked();
    let dir = scratch.join(target.name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("fuzz scratch directory");
    let path = dir.join(target.file);
    let mut corpus = target.seeds.clone();
    let mut m = Mutator::new(seed, &target.seeds);
    let mut report = Report {
        target: target.name.into(),
        execs: 0,
        accepted: 0,
        rejected: 0,
        findings: 0,
        corpus: 0,
        seconds: 0.0,
        slowest_ms: 0.0,
        peak_alloc_bytes: tracked.then_some(0),
        examples: Vec::new(),
    };
    let t0 = Instant::now();
    while report.execs < budget.execs && t0.elapsed().as_secs_f64() < budget.seconds {
        // The seeds first as they are, then mutants of the corpus.
        let input = if report.execs < target.seeds.len() {
            target.seeds[report.execs].clone()
        } else {
            let a = m.rng.below(corpus.len());
            let b = m.rng.below(corpus.len());
            m.mutate(&corpus[a], &corpus[b])
        };
        std::fs::write(&path, &input).expect("write fuzz input");
        let start = Instant::now();
        if tracked {
            LIVE.store(0, Ordering::SeqCst);
            PEAK.store(0, Ordering::SeqCst);
            TRACKING.store(true, Ordering::SeqCst);
        }
        let result = catching(|| (target.run)(&path));
        TRACKING.store(false, Ordering::SeqCst);
        let took = start.elapsed();
        report.execs += 1;
        report.slowest_ms = report.slowest_ms.max(took.as_secs_f64() * 1e3);
        let mut found = |kind: Kind, message: String| {
            report.findings += 1;
            if !report.examples.iter().any(|f| f.kind == kind) {
                report.examples.push(Finding { kind, message, input: input.clone() });
            }
        };
        if tracked {
            let peak = PEAK.load(Ordering::SeqCst);
            report.peak_alloc_bytes = report.peak_alloc_bytes.map(|p| p.max(peak));
            if peak > ALLOC_LIMIT {
                found(Kind::Allocation, format!("{peak} bytes live at once"));
            }
        }
        if took > SLOW {
            found(Kind::Slow, format!("{:.2} s", took.as_secs_f64()));
        }
        match result {
            Err(panic) => found(Kind::Panic, panic),
            Ok(Ok(())) => {
                report.accepted += 1;
                if corpus.len() < 256 && report.execs > target.seeds.len() {
                    corpus.push(input.clone());
                }
            }
            Ok(Err(e)) => {
                report.rejected += 1;
                if e.trim_end().contains('\n') {
                    found(Kind::MultiLineError, e);
                } else if !e.contains(target.file) {
                    found(Kind::ErrorWithoutFile, e);
                }
            }
        }
    }
    report.seconds = t0.elapsed().as_secs_f64();
    report.corpus = corpus.len();
    report
}

/// Save each example finding's input as `dir/<target>-<kind>.bin`; returns the paths.
pub fn save_findings(reports: &[Report], dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut out = Vec::new();
    for r in reports {
        for f in &r.examples {
            let p = dir.join(format!(
                "{}-{}.bin",
                r.target,
                serde_json::to_value(f.kind).unwrap().as_str().unwrap()
            ));
            crate::io::write_atomic(&p, &f.input)?;
            out.push(p);
        }
    }
    Ok(out)
}

fn seed_files(files: &[&str]) -> Vec<Vec<u8>> {
    files.iter().map(|f| f.as_bytes().to_vec()).collect()
}

/// Every parser under test, with its seeds (`scratch` holds the files some parsers read
/// beside their input, such as a sidecar's URDF).
pub fn targets(scratch: &Path) -> Vec<Target> {
    use crate::robot::RobotModel;
    let urdfs = [
        include_str!("../../assets/robots/t1_12dof.urdf"),
        include_str!("../../assets/robots/pendulum.urdf"),
        include_str!("../../assets/robots/g1_29dof.urdf"),
    ];
    let sidecars = [
        include_str!("../../assets/robots/t1_12dof.toml"),
        include_str!("../../assets/robots/t1_12dof_box.toml"),
        include_str!("../../assets/robots/t1_23dof.toml"),
        include_str!("../../assets/robots/g1_29dof.toml"),
        include_str!("../../assets/robots/pendulum.toml"),
    ];
    // The URDFs the sidecars name, beside the sidecar input.
    let side = scratch.join("sidecar-urdfs");
    std::fs::create_dir_all(&side).expect("fuzz scratch directory");
    for (name, text) in [
        ("t1_12dof.urdf", urdfs[0]),
        ("pendulum.urdf", urdfs[1]),
        ("g1_29dof.urdf", urdfs[2]),
        ("t1_23dof.urdf", include_str!("../../assets/robots/t1_23dof.urdf")),
    ] {
        std::fs::write(side.join(name), text).expect("fuzz scratch file");
    }
    let t1 = RobotModel::load("t1_12dof").expect("built-in robot");
    let manifest = include_str!("../../assets/fuzz/manifest.json");
    let m: serde_json::Value = serde_json::from_str(manifest).expect("seed manifest");
    let dim = |name: &str| {
        m["fields"].as_array().unwrap().iter().find(|f| f["name"] == name).unwrap()["dim"].as_u64().unwrap()
            as usize
    };
    let (log_task, wm_dim, act_dim) =
        (m["meta"]["task"].as_str().unwrap().to_string(), dim("wm_state"), dim("action"));
    let npy_seeds = vec![
        crate::rl::translog::npy_bytes(3, 2, &[0.0, 1.0, -2.5, 3.0, f32::MAX, 1e-30]),
        crate::rl::translog::npy_bytes(3, 2, &[0.0; 6]),
    ];
    vec![
        Target {
            name: "urdf",
            what: "URDF robot description (robot::model_from_urdf_file)",
            seeds: seed_files(&urdfs),
            file: "fuzz.urdf",
            run: Box::new(|p| crate::robot::model_from_urdf_file(p).map(drop).map_err(|e| e.to_string())),
        },
        Target {
            name: "sidecar",
            what: "robot sidecar TOML with the URDF it names (RobotModel::load_sidecar_file)",
            seeds: seed_files(&sidecars),
            file: "fuzz.toml",
            run: Box::new(|p| {
                // The input is written beside the URDFs.
                let here = p.parent().unwrap().parent().unwrap().join("sidecar-urdfs").join("fuzz.toml");
                std::fs::copy(p, &here).map_err(|e| e.to_string())?;
                RobotModel::load_sidecar_file(&here).map(drop).map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "overrides",
            what: "override TOML applied to a run, a world model and a finetuning config (--config)",
            seeds: seed_files(&[
                include_str!("../../assets/fuzz/overrides.toml"),
                include_str!("../../docs/configs/finetune-t1-cpu.toml"),
            ]),
            file: "fuzz.toml",
            run: Box::new(|p| {
                let o = crate::rl::Overrides::load(p).map_err(|e| e.to_string())?;
                for task in ["t1-lowdim-joystick", "pendulum"] {
                    let req = crate::rl::RunRequest {
                        task,
                        preset: None,
                        overrides: Some(&o),
                        envs: None,
                        steps: 1000,
                        seed: 0,
                        eval_every: 0,
                        eval_envs: None,
                    };
                    crate::rl::RunConfig::new(&req, crate::gpu::TrainBackend::Flex, "fuzz")
                        .map_err(|e| e.to_string())?;
                }
                let wm = o.apply("wm", &crate::wm::model::WmConfig::default()).map_err(|e| e.to_string())?;
                wm.validate().map_err(|e| format!("{}: {e}", p.display()))?;
                let ft =
                    o.apply("finetune", &crate::ft::FinetuneConfig::default()).map_err(|e| e.to_string())?;
                ft.validate().map_err(|e| format!("{}: {e}", p.display()))
            }),
        },
        Target {
            name: "target",
            what: "finetuning target TOML (ft::Target::load)",
            seeds: seed_files(&[
                include_str!("../../assets/targets/t1-sim-to-sim.toml"),
                include_str!("../../assets/targets/pendulum-damped.toml"),
                include_str!("../../assets/targets/pendulum-heavy.toml"),
            ]),
            file: "fuzz.toml",
            run: Box::new(|p| {
                crate::ft::target::Target::load(p.to_str().unwrap()).map(drop).map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "run-config",
            what: "a pretraining run's config.json (rl::read_config, --resume and --from-config)",
            seeds: seed_files(&[include_str!("../../assets/fuzz/run_config.json")]),
            file: "config.json",
            run: Box::new(|p| crate::rl::read_config(p).map(drop).map_err(|e| e.to_string())),
        },
        Target {
            name: "sac-state",
            what: "SAC checkpoint state.json (rl::checkpoint::read_state)",
            seeds: seed_files(&[include_str!("../../assets/fuzz/sac_state.json")]),
            file: "state.json",
            run: Box::new(|p| {
                let run = in_checkpoint(p)?;
                crate::rl::checkpoint::read_state(&run).map(drop).map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "wm-state",
            what: "world-model checkpoint state.json (wm::checkpoint::read_state)",
            seeds: seed_files(&[include_str!("../../assets/fuzz/wm_state.json")]),
            file: "state.json",
            run: Box::new(|p| {
                let run = in_checkpoint(p)?;
                crate::wm::checkpoint::read_state(&run).map(drop).map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "ft-state",
            what: "finetuning checkpoint state.json (ft::store::read_state)",
            seeds: seed_files(&[include_str!("../../assets/fuzz/ft_state.json")]),
            file: "state.json",
            run: Box::new(|p| {
                let run = in_checkpoint(p)?;
                crate::ft::store::read_state(&run).map(drop).map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "manifest",
            what: "transition-log manifest.json (wm::data::open_log)",
            seeds: seed_files(&[manifest]),
            file: "manifest.json",
            run: Box::new(move |p| {
                let dir = p.parent().unwrap();
                crate::wm::data::log_task(dir).map_err(|e| e.to_string())?;
                crate::wm::data::open_log(dir, &log_task, wm_dim, act_dim)
                    .map(drop)
                    .map_err(|e| e.to_string())
            }),
        },
        Target {
            name: "npy",
            what: "float32 .npy chunk file (wm::data::read_npy, as a 3 × 2 field)",
            seeds: npy_seeds,
            file: "field.npy",
            run: Box::new(|p| crate::wm::data::read_npy(p, 3, 2).map(drop).map_err(|e| e.to_string())),
        },
        Target {
            name: "states",
            what: "states JSON of lift model dynamics --states, on t1_12dof (robot::states::evaluate_file)",
            seeds: seed_files(&[include_str!("../../assets/fuzz/states_t1_12dof.json")]),
            file: "states.json",
            run: Box::new(move |p| crate::robot::states::evaluate_file(&t1, p).map(drop)),
        },
    ]
}

/// Move the input `p` to `<dir>/run/checkpoint/state.json`; returns the run directory.
fn in_checkpoint(p: &Path) -> Result<PathBuf, String> {
    let run = p.parent().unwrap().join("run");
    let ck = run.join("checkpoint");
    std::fs::create_dir_all(&ck).map_err(|e| e.to_string())?;
    std::fs::copy(p, ck.join("state.json")).map_err(|e| e.to_string())?;
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parser with planted bugs: the fuzzer must find each kind.
    fn planted() -> Target {
        Target {
            name: "planted",
            what: "a parser with planted bugs",
            seeds: vec![b"key = 12\nname = \"abc\"\n".to_vec()],
            file: "planted.toml",
            run: Box::new(|p| {
                let text = std::fs::read(p).unwrap();
                let s = String::from_utf8_lossy(&text);
                if s.contains("= -1\n") {
                    panic!("index out of bounds");
                }
                if s.contains("nan") {
                    return Err(format!("{}: bad value\n  here", p.display()));
                }
                if s.contains("inf") {
                    return Err("bad value".into());
                }
                if s.contains("1e308") {
                    let v = vec![0u8; ALLOC_LIMIT + 1];
                    std::hint::black_box(&v);
                }
                if s.len() < 5 { Err(format!("{}: too short", p.display())) } else { Ok(()) }
            }),
        }
    }

    #[test]
    fn the_fuzzer_finds_planted_panics_multiline_and_anonymous_errors() {
        let scratch = std::env::temp_dir().join(format!("lift-fuzz-test-{}", std::process::id()));
        let r = fuzz(&planted(), Budget { execs: 20_000, seconds: 60.0 }, 7, &scratch);
        let kinds: Vec<Kind> = r.examples.iter().map(|f| f.kind).collect();
        for k in [Kind::Panic, Kind::MultiLineError, Kind::ErrorWithoutFile] {
            assert!(kinds.contains(&k), "{k:?} not found in {} execs: {kinds:?}", r.execs);
        }
        let panic = r.examples.iter().find(|f| f.kind == Kind::Panic).unwrap();
        assert!(panic.message.contains("index out of bounds"), "{}", panic.message);
        assert!(String::from_utf8_lossy(&panic.input).contains("= -1\n"));
        assert!(r.accepted > 0 && r.rejected > 0);
        // The test binary has no counting allocator: allocations are reported as not counted
        // rather than as zero.
        assert_eq!(r.peak_alloc_bytes.is_some(), allocations_tracked());
        // Deterministic: the same seed gives the same run.
        let again = fuzz(&planted(), Budget { execs: 3_000, seconds: 60.0 }, 7, &scratch);
        let first = fuzz(&planted(), Budget { execs: 3_000, seconds: 60.0 }, 7, &scratch);
        assert_eq!(
            (again.accepted, again.rejected, again.findings),
            (first.accepted, first.rejected, first.findings)
        );
        std::fs::remove_dir_all(&scratch).unwrap();
    }

    #[test]
    fn mutants_stay_within_the_input_limit_and_change_the_input() {
        let seed = b"a = [1, 2.5, -3]\n[t]\nname = \"x\"\n".to_vec();
        let mut m = Mutator::new(3, std::slice::from_ref(&seed));
        let changed = (0..1000).filter(|_| m.mutate(&seed, &seed) != seed).count();
        assert!(changed > 900, "{changed} of 1000 mutants differ from the seed");
        let big = vec![b'x'; MAX_INPUT];
        assert!((0..200).all(|_| m.mutate(&big, &big).len() <= MAX_INPUT));
    }
}
