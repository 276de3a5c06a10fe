//! TensorBoard event files: TFRecord framing (little-endian u64 length, masked CRC-32C of the
//! length, the bytes, masked CRC-32C of the bytes) around `Event` protocol buffers, as
//! TensorFlow's `tensorflow/core/util/event.proto` and `summary.proto` define them. Only the
//! messages a scalar log needs are declared: an `Event` holding a file version, a `Summary` of
//! simple (f32) values, or a `SessionLog`.
//!
//! A resumed run appends a new file that starts with `SessionLog { status: START }` at the step
//! it resumes from: TensorBoard then drops the earlier files' events at or after that step (the
//! steps the checkpoint rolled back), as it does for a restarted TensorFlow job.

use prost::Message;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, PartialEq, prost::Message)]
pub struct Event {
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    #[prost(int64, tag = "2")]
    pub step: i64,
    #[prost(oneof = "What", tags = "3, 5, 7")]
    pub what: Option<What>,
}

#[derive(Clone, PartialEq, prost::Oneof)]
pub enum What {
    #[prost(string, tag = "3")]
    FileVersion(String),
    #[prost(message, tag = "5")]
    Summary(Summary),
    #[prost(message, tag = "7")]
    SessionLog(SessionLog),
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct Summary {
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct SummaryValue {
    #[prost(string, tag = "1")]
    pub tag: String,
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub struct SessionLog {
    /// 1 = START, 2 = STOP, 3 = CHECKPOINT.
    #[prost(int32, tag = "1")]
    pub status: i32,
    #[prost(string, tag = "3")]
    pub msg: String,
}

pub const SESSION_START: i32 = 1;

/// The masked CRC-32C of TFRecord: rotate right by 15, add a constant.
pub fn masked_crc(bytes: &[u8]) -> u32 {
    let c = crc32c::crc32c(bytes);
    c.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// One TFRecord: length, its masked CRC, the data, its masked CRC.
pub fn frame(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

/// The events of a file's complete records, in order, and the byte length they cover (less
/// than the file's where a kill tore the last record). A record with a wrong checksum or an
/// undecodable event ends the read like a torn one.
pub fn read_events(bytes: &[u8]) -> (Vec<Event>, usize) {
    let mut events = Vec::new();
    let mut at = 0;
    while bytes.len() >= at + 12 {
        let len_bytes = &bytes[at..at + 8];
        let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap());
        if masked_crc(len_bytes) != crc {
            break;
        }
        let Ok(len) = usize::try_from(u64::from_le_bytes(len_bytes.try_into().unwrap())) else { break };
        let Some(end) = len.checked_add(at + 16).filter(|&e| e <= bytes.len()) else { break };
        let data = &bytes[at + 12..end - 4];
        if masked_crc(data) != u32::from_le_bytes(bytes[end - 4..end].try_into().unwrap()) {
            break;
        }
        let Ok(event) = Event::decode(data) else { break };
        events.push(event);
        at = end;
    }
    (events, at)
}

/// The prefix of TensorBoard event file names (TensorBoard reads every file whose name holds
/// `tfevents`).
pub const PREFIX: &str = "events.out.tfevents.";

/// The event files in `dir`, oldest name first.
pub fn event_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(PREFIX)))
        .collect();
    files.sort();
    Ok(files)
}

/// Appends scalar events to one new event file.
pub struct EventWriter {
    file: std::fs::File,
    path: PathBuf,
}

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

impl EventWriter {
    /// A new event file in `dir` (which must exist), named so that later files sort after
    /// earlier ones. `restart_at`: the step a resumed run continues from (a `SessionLog` START
    /// there makes TensorBoard drop the earlier files' events from that step on).
    pub fn create(dir: &Path, restart_at: Option<i64>) -> std::io::Result<Self> {
        let t = now();
        let host = std::fs::read_to_string("/etc/hostname")
            .ok()
            .map(|h| h.trim().chars().filter(|c| c.is_ascii_alphanumeric() || *c == '-').collect::<String>())
            .filter(|h| !h.is_empty())
            .unwrap_or_else(|| "host".into());
        // Seconds with ten digits sort by time until the year 2286; pid and a counter keep two
        // files of one second apart.
        let mut k = 0;
        let path = loop {
            let p = dir.join(format!("{PREFIX}{:010}.{host}.{}.{k}.lift", t as u64, std::process::id()));
            if !p.exists() {
                break p;
            }
            k += 1;
        };
        let file = std::fs::OpenOptions::new().create_new(true).append(true).open(&path)?;
        let mut w = Self { file, path };
        w.write(&Event { wall_time: t, step: 0, what: Some(What::FileVersion("brain.Event:2".into())) })?;
        if let Some(step) = restart_at {
            let log = SessionLog { status: SESSION_START, msg: format!("resumed at step {step}") };
            w.write(&Event { wall_time: t, step, what: Some(What::SessionLog(log)) })?;
        }
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One event as one write (a kill leaves at most a torn last record, which readers skip).
    pub fn write(&mut self, event: &Event) -> std::io::Result<()> {
        self.file.write_all(&frame(&event.encode_to_vec()))
    }

    /// The scalars `values` (tag, value) at `step`, in one event.
    pub fn scalars(&mut self, step: i64, values: &[(String, f32)]) -> std::io::Result<()> {
        let value =
            values.iter().map(|(tag, v)| SummaryValue { tag: tag.clone(), simple_value: Some(*v) }).collect();
        self.write(&Event { wall_time: now(), step, what: Some(What::Summary(Summary { value })) })
    }
}

/// The numeric leaves of a JSON record as (tag, value), nested keys joined by `/`
/// (`losses/critic`, `eval/mean_return`); `skip` keys at the top level, strings, nulls and
/// non-finite values are left out, booleans become 0 or 1, array entries get their index.
pub fn scalars_of(record: &serde_json::Value, skip: &[&str]) -> Vec<(String, f32)> {
    fn walk(v: &serde_json::Value, tag: String, out: &mut Vec<(String, f32)>) {
        match v {
            serde_json::Value::Number(n) => {
                if let Some(x) = n.as_f64().filter(|x| x.is_finite()) {
                    out.push((tag, x as f32));
                }
            }
            serde_json::Value::Bool(b) => out.push((tag, f32::from(u8::from(*b)))),
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let t = if tag.is_empty() { k.clone() } else { format!("{tag}/{k}") };
                    walk(x, t, out);
                }
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, format!("{tag}/{i}"), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    match record {
        serde_json::Value::Object(m) => {
            for (k, x) in m.iter().filter(|(k, _)| !skip.contains(&k.as_str())) {
                walk(x, k.clone(), &mut out);
            }
        }
        v => walk(v, "value".into(), &mut out),
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_and_its_mask_match_published_values() {
        // CRC-32C check value (RFC 3720, iSCSI): "123456789" → 0xE3069283.
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
        // The mask by hand: rotate right 15 and add 0xa282ead8 (mod 2³²).
        let c: u32 = 0xe306_9283;
        let expect = ((c >> 15) | (c << 17)).wrapping_add(0xa282_ead8);
        assert_eq!(masked_crc(b"123456789"), expect);
    }

    #[test]
    fn an_event_encodes_to_the_protobuf_wire_bytes_by_hand() {
        // step 3 (field 2, varint), one value: tag "a" (field 1, len 1), simple_value 1.0
        // (field 2, fixed32 0x3f800000); wall time 0 is the default and not written.
        let e = Event {
            wall_time: 0.0,
            step: 3,
            what: Some(What::Summary(Summary {
                value: vec![SummaryValue { tag: "a".into(), simple_value: Some(1.0) }],
            })),
        };
        let value = [0x0a, 0x01, b'a', 0x15, 0x00, 0x00, 0x80, 0x3f];
        let mut expect = vec![0x10, 0x03, 0x2a, 10, 0x0a, 8];
        expect.extend_from_slice(&value);
        assert_eq!(e.encode_to_vec(), expect);
    }

    #[test]
    fn records_read_back_and_a_torn_or_corrupt_tail_ends_the_read() {
        let dir = std::env::temp_dir().join(format!("lift-tb-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut w = EventWriter::create(&dir, Some(7)).unwrap();
        w.scalars(7, &[("loss".into(), 0.5), ("eval/return".into(), -2.0)]).unwrap();
        w.scalars(8, &[("loss".into(), 0.25)]).unwrap();
        let bytes = std::fs::read(w.path()).unwrap();
        let (events, used) = read_events(&bytes);
        assert_eq!(used, bytes.len());
        assert_eq!(events.len(), 4);
        assert_eq!(events[0].what, Some(What::FileVersion("brain.Event:2".into())));
        assert!(matches!(&events[1].what, Some(What::SessionLog(s)) if s.status == SESSION_START));
        assert_eq!(events[1].step, 7);
        match &events[2].what {
            Some(What::Summary(s)) => {
                assert_eq!(s.value[1].tag, "eval/return");
                assert_eq!(s.value[1].simple_value, Some(-2.0));
            }
            other => panic!("{other:?}"),
        }
        // A kill in the last record: the complete ones still read.
        let (events, used) = read_events(&bytes[..bytes.len() - 3]);
        assert_eq!(events.len(), 3);
        assert!(used < bytes.len());
        let mut bad = bytes.clone();
        let n = bad.len();
        bad[n - 6] ^= 1;
        assert_eq!(read_events(&bad).0.len(), 3, "a flipped bit fails the data checksum");
        // A second writer in the same second gets its own file, sorted after the first.
        let w2 = EventWriter::create(&dir, None).unwrap();
        assert_eq!(event_files(&dir).unwrap(), vec![w.path().to_path_buf(), w2.path().to_path_buf()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn scalars_flatten_nested_records() {
        let r = serde_json::json!({
            "iteration": 4, "env_steps": 64, "losses": {"critic": 1.5, "actor": -0.5},
            "recent_return": null, "eval": {"mean_return": 2.0, "lin_vel_error": null},
            "name": "x", "done": true, "h": [1.0, 2.0]
        });
        let mut s = scalars_of(&r, &["iteration"]);
        s.sort_by(|a, b| a.0.cmp(&b.0));
        let tags: Vec<&str> = s.iter().map(|(t, _)| t.as_str()).collect();
        assert_eq!(
            tags,
            ["done", "env_steps", "eval/mean_return", "h/0", "h/1", "losses/actor", "losses/critic"]
        );
        assert_eq!(s[0].1, 1.0);
    }
}
