//! Frames to files: numbered PNGs in a directory, an animated GIF, or an MP4 encoded by
//! `ffmpeg` (H.264 from raw RGB on its standard input). Every file is written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{}: {what}", path.display())]
    Write { path: PathBuf, what: String },
    #[error("{}: ffmpeg is not installed (apt-get install ffmpeg, or write a .gif or a directory of PNGs)", path.display())]
    NoFfmpeg { path: PathBuf },
}

/// Where frames go, told by the output path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    Gif(PathBuf),
    Mp4(PathBuf),
    /// A directory of frame_0000.png, frame_0001.png, …
    Pngs(PathBuf),
}

impl Sink {
    /// `.gif` and `.mp4` files, anything else a directory. The file's directory (or the
    /// directory's parent) must exist.
    pub fn of(path: &Path) -> Result<Self, OutputError> {
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let sink = match ext.as_deref() {
            Some("gif") => Self::Gif(path.to_path_buf()),
            Some("mp4") => Self::Mp4(path.to_path_buf()),
            Some("png") => {
                return Err(OutputError::Write {
                    path: path.to_path_buf(),
                    what: "frames need a directory (PNG frames), a .gif or a .mp4".into(),
                });
            }
            _ => Self::Pngs(path.to_path_buf()),
        };
        if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty())
            && !dir.is_dir()
        {
            return Err(OutputError::Write {
                path: path.to_path_buf(),
                what: format!("directory {} does not exist (create it first)", dir.display()),
            });
        }
        if matches!(sink, Self::Mp4(_)) && !ffmpeg_available() {
            return Err(OutputError::NoFfmpeg { path: path.to_path_buf() });
        }
        Ok(sink)
    }

    /// Write RGB8 `frames` of `w` × `h` at `fps` frames per second. Returns the files written.
    pub fn write(&self, frames: &[Vec<u8>], w: u32, h: u32, fps: f64) -> Result<Vec<PathBuf>, OutputError> {
        let err = |path: &Path, what: String| OutputError::Write { path: path.to_path_buf(), what };
        match self {
            Self::Pngs(dir) => {
                std::fs::create_dir_all(dir).map_err(|e| err(dir, e.to_string()))?;
                let mut out = Vec::new();
                for (i, f) in frames.iter().enumerate() {
                    let p = dir.join(format!("frame_{i:04}.png"));
                    let bytes = crate::plot::encode_png(f, w, h).map_err(|e| err(&p, e.to_string()))?;
                    crate::io::write_atomic(&p, &bytes).map_err(|e| err(&p, e.to_string()))?;
                    out.push(p);
                }
                Ok(out)
            }
            Self::Gif(path) => {
                let bytes = gif_bytes(frames, w, h, fps).map_err(|e| err(path, e))?;
                crate::io::write_atomic(path, &bytes).map_err(|e| err(path, e.to_string()))?;
                Ok(vec![path.clone()])
            }
            Self::Mp4(path) => {
                let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
                name.push(".tmp.mp4");
                let tmp = path.with_file_name(name);
                let mut child = std::process::Command::new("ffmpeg")
                    .args(["-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
                    .args(["-s", &format!("{w}x{h}"), "-r", &format!("{fps}"), "-i", "-"])
                    .args(["-c:v", "libx264", "-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
                    .arg(&tmp)
                    .stdin(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .map_err(|_| OutputError::NoFfmpeg { path: path.clone() })?;
                let mut stdin = child.stdin.take().expect("piped stdin");
                for f in frames {
                    stdin.write_all(f).map_err(|e| err(path, format!("ffmpeg: {e}")))?;
                }
                drop(stdin);
                let out = child.wait_with_output().map_err(|e| err(path, e.to_string()))?;
                if !out.status.success() {
                    let _ = std::fs::remove_file(&tmp);
                    let msg = String::from_utf8_lossy(&out.stderr);
                    return Err(err(path, format!("ffmpeg: {}", crate::io::one_line(msg.trim()))));
                }
                std::fs::rename(&tmp, path).map_err(|e| err(path, e.to_string()))?;
                Ok(vec![path.clone()])
            }
        }
    }
}

fn ffmpeg_available() -> bool {
    std::process::Command::new("ffmpeg")
        .arg("-version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// An endlessly looping GIF of the frames (each quantized to its own 256-colour palette).
pub fn gif_bytes(frames: &[Vec<u8>], w: u32, h: u32, fps: f64) -> Result<Vec<u8>, String> {
    let (w16, h16) =
        (u16::try_from(w).map_err(|e| e.to_string())?, u16::try_from(h).map_err(|e| e.to_string())?);
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w16, h16, &[]).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(|e| e.to_string())?;
        let delay = (100.0 / fps.max(1.0)).round().clamp(2.0, 65535.0) as u16;
        for f in frames {
            let mut frame = gif::Frame::from_rgb_speed(w16, h16, f, 10);
            frame.delay = delay;
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}
