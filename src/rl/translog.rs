//! Transition logs for world-model pretraining: every transition's privileged state (and the
//! task's world-model state where it has one), action, next states, reward, terminated and
//! truncated, in chunks of `.npy` files (one per field per chunk, readable by `numpy.load` with
//! no custom code) and a `manifest.json` (fields, shapes, dtypes, chunks, task and config).
//! Every file is written to a temporary name and renamed into place, on a writer thread, so
//! the training loop only hands over filled chunks.

use std::path::{Path, PathBuf};

use crate::io::write_atomic;
use std::sync::mpsc;

use serde_json::json;

/// An `.npy` (format 1.0) file of a row-major f32 matrix.
pub fn npy_bytes(rows: usize, cols: usize, data: &[f32]) -> Vec<u8> {
    assert_eq!(data.len(), rows * cols);
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded to a multiple of 64.
    let total = (10 + header.len() + 1).div_ceil(64) * 64;
    while 10 + header.len() + 1 < total {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(total + 4 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for x in data {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// Read an `.npy` (format 1.0) file of a little-endian float32 C-order matrix (what
/// `npy_bytes` writes, and `numpy.save` of such an array): its (rows, cols) and values. A
/// one-dimensional array reads as one column. Errors say what is wrong with the file; the
/// caller names it.
pub fn read_npy(bytes: &[u8]) -> Result<(usize, usize, Vec<f32>), String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an .npy file".into());
    }
    if bytes[6] != 1 {
        return Err(format!(".npy version {} (expected 1)", bytes[6]));
    }
    let n = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let (Some(header), Some(body)) = (bytes.get(10..10 + n), bytes.get(10 + n..)) else {
        return Err("truncated .npy header".into());
    };
    let header = String::from_utf8_lossy(header);
    if !header.contains("'descr': '<f4'") || !header.contains("'fortran_order': False") {
        return Err(format!(
            "expected little-endian float32 in C order, header {}",
            crate::io::one_line(&header)
        ));
    }
    let shape = header
        .find("'shape': (")
        .map(|i| &header[i + 10..])
        .and_then(|rest| rest.find(')').map(|j| &rest[..j]))
        .ok_or_else(|| format!("no shape in header {}", crate::io::one_line(&header)))?;
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty())
        .map(|d| {
            d.parse::<usize>().map_err(|_| {
                format!("shape ({}): `{}` is not a size", crate::io::one_line(shape), crate::io::one_line(d))
            })
        })
        .collect::<Result<_, _>>()?;
    let (rows, cols) = match dims[..] {
        [r] => (r, 1),
        [r, c] => (r, c),
        _ => return Err(format!("shape ({}): expected a matrix", crate::io::one_line(shape))),
    };
    let want = rows.checked_mul(cols).and_then(|v| v.checked_mul(4));
    if want != Some(body.len()) {
        return Err(format!("truncated: {} data bytes for {rows} × {cols} float32", body.len()));
    }
    Ok((rows, cols, body.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()))
}

const FORMAT: &str = "lift transition log 1";

struct Chunk {
    index: usize,
    rows: usize,
    data: Vec<Vec<f32>>,
}

/// A transition log being written. Chunks go to a writer thread; `sync` waits until every row
/// handed over is on disk and in the manifest (training calls it before each checkpoint, so a
/// checkpoint never gets ahead of its log).
pub struct TransitionLog {
    pub dir: PathBuf,
    pub fields: Vec<(String, usize)>,
    chunk_rows: usize,
    pending: Vec<Vec<f32>>,
    pending_rows: usize,
    next_chunk: usize,
    tx: Option<mpsc::SyncSender<Chunk>>,
    /// Chunks written so far, one message per chunk.
    written: mpsc::Receiver<usize>,
    acked: usize,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
}

/// What `TransitionLog::resume` found and did in an existing log.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LogRepair {
    /// Rows the manifest held (adopted chunks included).
    pub rows: usize,
    /// Complete chunks a kill left out of the manifest, adopted (with their rows).
    pub adopted: Vec<(String, usize)>,
    /// Incomplete chunk directories and temporary files removed.
    pub removed: Vec<String>,
}

fn err(path: &Path, what: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("{}: {}", path.display(), crate::io::one_line(&what.to_string())),
    )
}

impl TransitionLog {
    /// A log in `dir` (created; an existing manifest there is an error, never overwritten).
    pub fn create(
        dir: &Path,
        fields: &[(&str, usize)],
        chunk_rows: usize,
        meta: serde_json::Value,
    ) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let manifest_path = dir.join("manifest.json");
        if manifest_path.exists() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                format!("{}: holds a transition log already (manifest.json)", dir.display()),
            ));
        }
        let segments = vec![json!({"first_row": 0, "start_iteration": 0})];
        Ok(Self::start(dir, fields, chunk_rows, meta, Vec::new(), segments))
    }

    /// Continue the log in `dir` for a run resumed at batched step `start_iteration` with
    /// `envs` parallel envs: the manifest must list the same fields and be for the same task
    /// (`meta.task`) and env count (`meta.envs`). What a kill left is repaired first: complete
    /// chunk directories missing from the manifest are adopted, incomplete ones and temporary
    /// files removed. The last logged step of every env is marked truncated (the resumed run
    /// starts new episodes, so no H-step window may run across the restart), and the manifest
    /// records where the new segment starts (`segments`). Rows logged after the checkpoint the
    /// run resumes from are kept: they are real transitions.
    pub fn resume(
        dir: &Path,
        fields: &[(&str, usize)],
        chunk_rows: usize,
        meta: serde_json::Value,
        start_iteration: usize,
    ) -> std::io::Result<(Self, LogRepair)> {
        let mpath = dir.join("manifest.json");
        let text = std::fs::read_to_string(&mpath)?;
        let m: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| err(&mpath, format!("not valid JSON ({e})")))?;
        if m["format"] != FORMAT {
            return Err(err(&mpath, format!("field `format` is not \"{FORMAT}\"")));
        }
        let want: Vec<_> =
            fields.iter().map(|(n, d)| json!({"name": n, "dim": d, "dtype": "float32"})).collect();
        if m["fields"].as_array() != Some(&want) {
            return Err(err(&mpath, "field `fields` differs from what this run logs"));
        }
        for key in ["task", "envs"] {
            if m["meta"][key] != meta[key] {
                return Err(err(
                    &mpath,
                    format!("field `meta.{key}` is {}, this run has {}", m["meta"][key], meta[key]),
                ));
            }
        }
        let envs =
            meta["envs"].as_u64().filter(|&e| e > 0).ok_or_else(|| err(&mpath, "no `meta.envs`"))? as usize;
        let mut repair = LogRepair::default();
        let mut chunks: Vec<serde_json::Value> = Vec::new();
        for (i, c) in
            m["chunks"].as_array().ok_or_else(|| err(&mpath, "no field `chunks`"))?.iter().enumerate()
        {
            let name = c["dir"].as_str().filter(|n| *n == format!("chunk_{i:06}"));
            let (Some(name), Some(rows)) = (name, c["rows"].as_u64()) else {
                return Err(err(&mpath, format!("chunks[{i}] is not `chunk_{i:06}` with `rows`")));
            };
            chunk_rows_of(&dir.join(name), fields).filter(|&r| r == rows as usize).ok_or_else(|| {
                err(
                    &dir.join(name),
                    format!("listed in the manifest with {rows} rows but missing or incomplete"),
                )
            })?;
            chunks.push(json!({"dir": name, "rows": rows}));
        }
        // Whatever else is there: complete chunks (numbered next) are adopted, the rest removed.
        let mut names: Vec<String> = std::fs::read_dir(dir)?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("chunk_") || n.ends_with(".tmp"))
            .collect();
        names.sort();
        for name in names {
            let path = dir.join(&name);
            if chunks.iter().any(|c| c["dir"] == name.as_str()) {
                for f in std::fs::read_dir(&path)?.flatten() {
                    if f.file_name().to_string_lossy().ends_with(".tmp") {
                        std::fs::remove_file(f.path())?;
                        repair.removed.push(format!("{name}/{}", f.file_name().to_string_lossy()));
                    }
                }
                continue;
            }
            let rows = (name == format!("chunk_{:06}", chunks.len()))
                .then(|| chunk_rows_of(&path, fields))
                .flatten()
                .filter(|r| r % envs == 0 && *r > 0);
            match rows {
                Some(rows) => {
                    chunks.push(json!({"dir": name, "rows": rows}));
                    repair.adopted.push((name, rows));
                }
                None => {
                    if path.is_dir() {
                        std::fs::remove_dir_all(&path)?;
                    } else {
                        std::fs::remove_file(&path)?;
                    }
                    repair.removed.push(name);
                }
            }
        }
        repair.rows = chunks.iter().map(|c| c["rows"].as_u64().unwrap() as usize).sum();
        if let Some(last) = chunks.last() {
            let path = dir.join(last["dir"].as_str().unwrap()).join("truncated.npy");
            let (rows, _, mut t) = read_npy(&std::fs::read(&path)?).map_err(|e| err(&path, e))?;
            for v in &mut t[rows.saturating_sub(envs)..] {
                *v = 1.0;
            }
            write_atomic(&path, &npy_bytes(rows, 1, &t))?;
        }
        let mut segments = m["segments"].as_array().cloned().unwrap_or_default();
        segments.push(json!({"first_row": repair.rows, "start_iteration": start_iteration}));
        let mut log = Self::start(dir, fields, chunk_rows, meta, chunks, segments);
        log.acked = log.next_chunk;
        Ok((log, repair))
    }

    fn start(
        dir: &Path,
        fields: &[(&str, usize)],
        chunk_rows: usize,
        meta: serde_json::Value,
        mut chunks: Vec<serde_json::Value>,
        segments: Vec<serde_json::Value>,
    ) -> Self {
        let fields: Vec<(String, usize)> = fields.iter().map(|(n, d)| (n.to_string(), *d)).collect();
        // Bounded: at most two chunks wait for the disk before the loop blocks.
        let (tx, rx) = mpsc::sync_channel::<Chunk>(2);
        let (done_tx, written) = mpsc::channel::<usize>();
        let (wdir, wfields) = (dir.to_path_buf(), fields.clone());
        let next_chunk = chunks.len();
        let writer = std::thread::spawn(move || -> std::io::Result<()> {
            let manifest = |chunks: &Vec<serde_json::Value>| {
                let f: Vec<_> =
                    wfields.iter().map(|(n, d)| json!({"name": n, "dim": d, "dtype": "float32"})).collect();
                let rows: usize = chunks.iter().map(|c| c["rows"].as_u64().unwrap() as usize).sum();
                json!({"format": FORMAT, "fields": f, "chunks": chunks, "rows": rows,
                    "segments": segments, "meta": meta})
            };
            write_atomic(
                &wdir.join("manifest.json"),
                serde_json::to_string_pretty(&manifest(&chunks))?.as_bytes(),
            )?;
            for c in rx {
                let name = format!("chunk_{:06}", c.index);
                let cdir = wdir.join(&name);
                std::fs::create_dir_all(&cdir)?;
                for ((field, dim), data) in wfields.iter().zip(&c.data) {
                    write_atomic(&cdir.join(format!("{field}.npy")), &npy_bytes(c.rows, *dim, data))?;
                }
                chunks.push(json!({"dir": name, "rows": c.rows}));
                write_atomic(
                    &wdir.join("manifest.json"),
                    serde_json::to_string_pretty(&manifest(&chunks))?.as_bytes(),
                )?;
                let _ = done_tx.send(c.index);
            }
            Ok(())
        });
        Self {
            dir: dir.to_path_buf(),
            pending: vec![Vec::new(); fields.len()],
            fields,
            chunk_rows: chunk_rows.max(1),
            pending_rows: 0,
            next_chunk,
            tx: Some(tx),
            written,
            acked: 0,
            writer: Some(writer),
        }
    }

    /// Append `rows` transitions: one row-major slice per field, in field order.
    pub fn push(&mut self, rows: usize, fields: &[&[f32]]) -> std::io::Result<()> {
        assert_eq!(fields.len(), self.fields.len(), "one slice per logged field");
        for ((buf, (name, dim)), data) in self.pending.iter_mut().zip(&self.fields).zip(fields) {
            assert_eq!(
                data.len(),
                rows * dim,
                "field `{name}`: {} values for {rows} rows of {dim}",
                data.len()
            );
            buf.extend_from_slice(data);
        }
        self.pending_rows += rows;
        if self.pending_rows >= self.chunk_rows {
            self.flush()?;
        }
        Ok(())
    }

    /// Hand the pending rows to the writer as a chunk.
    fn flush(&mut self) -> std::io::Result<()> {
        if self.pending_rows == 0 {
            return Ok(());
        }
        let data = std::mem::replace(&mut self.pending, vec![Vec::new(); self.fields.len()]);
        let chunk = Chunk { index: self.next_chunk, rows: self.pending_rows, data };
        self.next_chunk += 1;
        self.pending_rows = 0;
        let sent = self.tx.as_ref().map(|tx| tx.send(chunk));
        if sent.is_none() || sent.is_some_and(|r| r.is_err()) {
            // The writer stopped: its error is the one to report.
            return self.finish();
        }
        Ok(())
    }

    /// Write the pending rows and wait until every chunk handed over is on disk and listed in
    /// the manifest.
    pub fn sync(&mut self) -> std::io::Result<()> {
        self.flush()?;
        while self.acked < self.next_chunk {
            match self.written.recv() {
                Ok(_) => self.acked += 1,
                // The writer stopped before writing everything: its error says why.
                Err(_) => {
                    self.finish()?;
                    return Err(std::io::Error::other("transition log writer stopped"));
                }
            }
        }
        Ok(())
    }

    /// Write what is pending and wait for the writer; returns its first error.
    pub fn finish(&mut self) -> std::io::Result<()> {
        if self.tx.is_some() && self.pending_rows > 0 {
            let data = std::mem::replace(&mut self.pending, vec![Vec::new(); self.fields.len()]);
            let chunk = Chunk { index: self.next_chunk, rows: self.pending_rows, data };
            self.next_chunk += 1;
            self.pending_rows = 0;
            let _ = self.tx.as_ref().unwrap().send(chunk);
        }
        self.tx = None;
        match self.writer.take() {
            Some(w) => {
                w.join().unwrap_or_else(|_| Err(std::io::Error::other("transition log writer panicked")))
            }
            None => Ok(()),
        }
    }
}

/// The row count of chunk directory `dir` when every field's `.npy` is there, complete, and of
/// one row count with the field's width; `None` otherwise.
fn chunk_rows_of(dir: &Path, fields: &[(&str, usize)]) -> Option<usize> {
    let mut rows = None;
    for (name, dim) in fields {
        let (r, c, _) = read_npy(&std::fs::read(dir.join(format!("{name}.npy"))).ok()?).ok()?;
        if c != *dim || rows.is_some_and(|x| x != r) {
            return None;
        }
        rows = Some(r);
    }
    rows
}

impl Drop for TransitionLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal `.npy` reader for the test (what numpy.load does for this format).
    fn numpy_load(path: &Path) -> (Vec<usize>, Vec<f32>) {
        let b = std::fs::read(path).unwrap();
        assert_eq!(&b[..8], b"\x93NUMPY\x01\x00");
        let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0, "header alignment");
        let header = std::str::from_utf8(&b[10..10 + hl]).unwrap();
        assert!(header.contains("'descr': '<f4'") && header.contains("'fortran_order': False"));
        let shape: Vec<usize> = header[header.find("(").unwrap() + 1..header.find(")").unwrap()]
            .split(',')
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.trim().parse().unwrap())
            .collect();
        let data = b[10 + hl..].chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        (shape, data)
    }

    #[test]
    fn chunks_and_manifest_round_trip_and_nothing_is_left_half_written() {
        let dir = std::env::temp_dir().join(format!("lift-translog-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut log =
            TransitionLog::create(&dir, &[("state", 3), ("reward", 1)], 5, json!({"task": "test"})).unwrap();
        for step in 0..4 {
            let s: Vec<f32> = (0..2 * 3).map(|i| (step * 100 + i) as f32).collect();
            let r: Vec<f32> = (0..2).map(|i| (step * 10 + i) as f32).collect();
            log.push(2, &[&s, &r]).unwrap();
        }
        log.finish().unwrap();
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
        assert_eq!(m["rows"], 8);
        assert_eq!(m["chunks"].as_array().unwrap().len(), 2);
        assert_eq!(m["meta"]["task"], "test");
        let (shape, data) = numpy_load(&dir.join("chunk_000000/state.npy"));
        assert_eq!(shape, vec![6, 3]);
        assert_eq!(&data[..6], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(data[6], 100.0);
        let (shape, data) = numpy_load(&dir.join("chunk_000001/reward.npy"));
        assert_eq!((shape, data), (vec![2, 1], vec![30.0, 31.0]));
        let leftovers = walk(&dir).into_iter().filter(|p| p.extension().is_some_and(|e| e == "tmp")).count();
        assert_eq!(leftovers, 0);
        // A second log into the same directory is refused, and the first is untouched.
        let again = TransitionLog::create(&dir, &[("state", 3)], 5, json!({}));
        assert!(again.is_err_and(|e| e.to_string().contains("manifest.json")));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_resumed_log_adopts_complete_chunks_drops_partial_ones_and_cuts_windows_at_the_restart() {
        let dir = std::env::temp_dir().join(format!("lift-translog-resume-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let fields = [("state", 2), ("truncated", 1)];
        let meta = json!({"task": "test", "envs": 2});
        let rows = |k: f32| (vec![k; 4], vec![0.0f32; 2]);
        let mut log = TransitionLog::create(&dir, &fields, 100, meta.clone()).unwrap();
        for k in 0..3 {
            let (s, t) = rows(k as f32);
            log.push(2, &[&s, &t]).unwrap();
            log.sync().unwrap();
        }
        log.finish().unwrap();
        // What a kill leaves: a complete chunk the manifest does not list yet, a half-written
        // one after it, and a temporary file.
        let m = |d: &Path| -> serde_json::Value {
            serde_json::from_slice(&std::fs::read(d.join("manifest.json")).unwrap()).unwrap()
        };
        let listed = m(&dir);
        assert_eq!((listed["rows"].as_u64(), listed["chunks"].as_array().unwrap().len()), (Some(6), 3));
        std::fs::create_dir_all(dir.join("chunk_000003")).unwrap();
        std::fs::write(dir.join("chunk_000003/state.npy"), npy_bytes(2, 2, &[9.0; 4])).unwrap();
        std::fs::write(dir.join("chunk_000003/truncated.npy"), npy_bytes(2, 1, &[0.0; 2])).unwrap();
        std::fs::create_dir_all(dir.join("chunk_000004")).unwrap();
        std::fs::write(dir.join("chunk_000004/state.npy"), &npy_bytes(2, 2, &[9.0; 4])[..70]).unwrap();
        std::fs::write(dir.join("manifest.json.tmp"), "{").unwrap();
        let (mut log, repair) = TransitionLog::resume(&dir, &fields, 100, meta.clone(), 2).unwrap();
        assert_eq!(repair.rows, 8);
        assert_eq!(repair.adopted, vec![("chunk_000003".to_string(), 2)]);
        assert_eq!(repair.removed, vec!["chunk_000004".to_string(), "manifest.json.tmp".to_string()]);
        // The last step of both envs before the restart is now truncated; earlier ones are not.
        let t = |c: &str| read_npy(&std::fs::read(dir.join(c).join("truncated.npy")).unwrap()).unwrap().2;
        assert_eq!((t("chunk_000003"), t("chunk_000002")), (vec![1.0, 1.0], vec![0.0, 0.0]));
        let (s, tr) = rows(5.0);
        log.push(2, &[&s, &tr]).unwrap();
        log.finish().unwrap();
        let after = m(&dir);
        assert_eq!(after["rows"], 10);
        assert_eq!(after["chunks"][4]["dir"], "chunk_000004");
        assert_eq!(
            after["segments"],
            json!([{"first_row": 0, "start_iteration": 0}, {"first_row": 8, "start_iteration": 2}])
        );
        // Another task or env count, or other fields, are refused naming the manifest field.
        let e =
            TransitionLog::resume(&dir, &fields, 100, json!({"task": "test", "envs": 4}), 3).err().unwrap();
        assert!(e.to_string().contains("meta.envs"), "{e}");
        let e = TransitionLog::resume(&dir, &[("state", 3)], 100, meta.clone(), 3).err().unwrap();
        assert!(e.to_string().contains("`fields`"), "{e}");
        // A chunk the manifest lists but the disk lost is an error, not a silent gap.
        std::fs::remove_file(dir.join("chunk_000001/state.npy")).unwrap();
        let e = TransitionLog::resume(&dir, &fields, 100, meta, 3).err().unwrap();
        assert!(e.to_string().contains("chunk_000001"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn npy_headers_that_lie_about_their_shape_are_errors() {
        let good = npy_bytes(3, 2, &[1.0; 6]);
        assert_eq!(read_npy(&good).unwrap(), (3, 2, vec![1.0; 6]));
        // The header with `from` replaced by `to` (bytes, as the magic is not UTF-8).
        let with = |from: &str, to: &str| {
            let at = good.windows(from.len()).position(|w| w == from.as_bytes()).unwrap();
            [&good[..at], to.as_bytes(), &good[at + from.len()..]].concat()
        };
        assert!(read_npy(&good[..good.len() - 1]).unwrap_err().contains("truncated"));
        let e = read_npy(&with("(3, 2)", "(3, 2, 1)")).unwrap_err();
        assert!(e.contains("matrix"), "{e}");
        assert!(read_npy(&with("(3, 2)", "(x, 2)")).unwrap_err().contains("not a size"));
        assert!(read_npy(&with("'<f4'", "'<f8'")).unwrap_err().contains("float32"));
        // A shape whose byte count overflows is refused before anything is allocated.
        let huge = with("(3, 2)", "(99999999999999999999, 2)");
        assert!(read_npy(&huge).unwrap_err().contains("not a size"));
        let huge = with("(3, 2)", "(9223372036854775807, 4)");
        assert!(read_npy(&huge).unwrap_err().contains("truncated"));
    }

    fn walk(dir: &Path) -> Vec<PathBuf> {
        let mut out = Vec::new();
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() { out.extend(walk(&p)) } else { out.push(p) }
        }
        out
    }
}
