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

struct Chunk {
    index: usize,
    rows: usize,
    data: Vec<Vec<f32>>,
}

pub struct TransitionLog {
    pub dir: PathBuf,
    pub fields: Vec<(String, usize)>,
    chunk_rows: usize,
    pending: Vec<Vec<f32>>,
    pending_rows: usize,
    next_chunk: usize,
    tx: Option<mpsc::SyncSender<Chunk>>,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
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
        let fields: Vec<(String, usize)> = fields.iter().map(|(n, d)| (n.to_string(), *d)).collect();
        // Bounded: at most two chunks wait for the disk before the loop blocks.
        let (tx, rx) = mpsc::sync_channel::<Chunk>(2);
        let (wdir, wfields) = (dir.to_path_buf(), fields.clone());
        let writer = std::thread::spawn(move || -> std::io::Result<()> {
            let mut chunks: Vec<serde_json::Value> = Vec::new();
            let manifest = |chunks: &Vec<serde_json::Value>| {
                let f: Vec<_> =
                    wfields.iter().map(|(n, d)| json!({"name": n, "dim": d, "dtype": "float32"})).collect();
                let rows: usize = chunks.iter().map(|c| c["rows"].as_u64().unwrap() as usize).sum();
                json!({"format": "lift transition log 1", "fields": f, "chunks": chunks, "rows": rows, "meta": meta})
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
            }
            Ok(())
        });
        Ok(Self {
            dir: dir.to_path_buf(),
            pending: vec![Vec::new(); fields.len()],
            fields,
            chunk_rows: chunk_rows.max(1),
            pending_rows: 0,
            next_chunk: 0,
            tx: Some(tx),
            writer: Some(writer),
        })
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

impl Drop for TransitionLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal `.npy` reader for the test (what numpy.load does for this format).
    fn read_npy(path: &Path) -> (Vec<usize>, Vec<f32>) {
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
        let (shape, data) = read_npy(&dir.join("chunk_000000/state.npy"));
        assert_eq!(shape, vec![6, 3]);
        assert_eq!(&data[..6], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(data[6], 100.0);
        let (shape, data) = read_npy(&dir.join("chunk_000001/reward.npy"));
        assert_eq!((shape, data), (vec![2, 1], vec![30.0, 31.0]));
        let leftovers = walk(&dir).into_iter().filter(|p| p.extension().is_some_and(|e| e == "tmp")).count();
        assert_eq!(leftovers, 0);
        // A second log into the same directory is refused, and the first is untouched.
        let again = TransitionLog::create(&dir, &[("state", 3)], 5, json!({}));
        assert!(again.is_err_and(|e| e.to_string().contains("manifest.json")));
        std::fs::remove_dir_all(&dir).unwrap();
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
