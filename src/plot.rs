//! `lift plot`: figures of runs' `metrics.jsonl` as PNG or SVG, headless (plotters' bitmap
//! backend with a bundled font, DejaVu Sans, `assets/fonts`). Which figures a run gets depends
//! on what it is: pretraining (return, episode length, tracking errors, losses, α, env-steps/s
//! against env steps and wall-clock), world-model training (NLL and MSE against epochs, the
//! held-out error against the prediction horizon) or finetuning (evaluation and collection
//! return, losses against target env steps). Runs that differ only in their seed are drawn as
//! one curve: the mean, with a band of ± one standard deviation across the seeds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::logs::tensorboard::scalars_of;

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{}: {what}", path.display())]
    Input { path: PathBuf, what: String },
    #[error("{}: {what}", path.display())]
    Output { path: PathBuf, what: String },
}

/// What kind of run a directory holds, told by its records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunKind {
    Pretrain,
    WorldModel,
    Finetune,
}

/// One run's records, flattened to `tag → value` (`losses/critic`, `eval/mean_return`), with
/// the derived `wallclock_s` (seconds since the run began, resumed parts added on) and, for
/// pretraining, `env_steps_per_s`.
#[derive(Clone, Debug)]
pub struct RunCurves {
    pub dir: PathBuf,
    pub kind: RunKind,
    pub records: Vec<BTreeMap<String, f64>>,
    /// Per-record vectors kept whole (the world model's per-horizon error).
    pub horizon_mse: Option<Vec<f64>>,
    /// config.json without its seeds and machine details: runs with equal keys are seeds of
    /// one setting.
    pub group_key: String,
}

fn input(path: &Path, what: impl Into<String>) -> PlotError {
    PlotError::Input { path: path.to_path_buf(), what: what.into() }
}

/// Read the run in `dir`: `metrics.jsonl` (torn or unparsable lines are skipped, as a killed
/// run may leave one) and `config.json` (optional; it only groups seeds).
pub fn load_run(dir: &Path) -> Result<RunCurves, PlotError> {
    let path = dir.join(crate::logs::MetricsLog::FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound if !dir.is_dir() => input(dir, "no such run directory"),
        std::io::ErrorKind::NotFound => {
            input(&path, "missing: not a run directory of lift pretrain, wm train or finetune")
        }
        _ => input(&path, format!("cannot read: {e}")),
    })?;
    let values: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .filter(|v: &serde_json::Value| v.is_object())
        .collect();
    let first = values.first().ok_or_else(|| input(&path, "no records yet"))?;
    let kind = if first.get("holdout_nll").is_some() {
        RunKind::WorldModel
    } else if first.get("method").is_some() && first.get("epoch").is_some() {
        RunKind::Finetune
    } else if first.get("iteration").is_some() && first.get("losses").is_some() {
        RunKind::Pretrain
    } else {
        return Err(input(
            &path,
            "records of an unknown kind (expected lift pretrain, wm train or finetune)",
        ));
    };
    let mut records: Vec<BTreeMap<String, f64>> = Vec::with_capacity(values.len());
    // Pretraining reports seconds since its process began: a resumed part starts again near 0
    // and counts its env steps from where it resumed. The others report each epoch's time.
    let (mut offset, mut last_wall, mut last_s, mut seg_steps) = (0.0, 0.0, 0.0, 0.0);
    for v in &values {
        let mut r: BTreeMap<String, f64> =
            scalars_of(v, &[]).into_iter().map(|(k, x)| (k, x as f64)).collect();
        let wall = match kind {
            RunKind::Pretrain => {
                let s = r.get("seconds").copied().unwrap_or(0.0);
                if s < last_s {
                    offset = last_wall;
                    seg_steps = records.last().and_then(|p| p.get("env_steps").copied()).unwrap_or(0.0);
                }
                last_s = s;
                if let Some(n) = r.get("env_steps").copied().filter(|_| s > 0.0) {
                    r.insert("env_steps_per_s".into(), (n - seg_steps) / s);
                }
                s + offset
            }
            RunKind::WorldModel => last_wall + r.get("seconds").copied().unwrap_or(0.0),
            RunKind::Finetune => {
                last_wall + r.iter().filter(|(k, _)| k.starts_with("seconds/")).map(|(_, x)| x).sum::<f64>()
            }
        };
        last_wall = wall;
        r.insert("wallclock_s".into(), wall);
        records.push(r);
    }
    let horizon_mse = (kind == RunKind::WorldModel)
        .then(|| values.last().and_then(|v| v.get("holdout_mse_steps")).and_then(|a| a.as_array().cloned()))
        .flatten()
        .map(|a| a.iter().filter_map(|x| x.as_f64()).collect());
    let group_key = match std::fs::read_to_string(dir.join("config.json")) {
        Ok(t) => {
            serde_json::from_str::<serde_json::Value>(&t).map(|v| strip_seeds(v).to_string()).unwrap_or(t)
        }
        Err(_) => dir.display().to_string(),
    };
    Ok(RunCurves { dir: dir.to_path_buf(), kind, records, horizon_mse, group_key })
}

/// A config without the fields that differ between seeds of one setting, and without the
/// measurement-only settings that change nothing a run learns (`drift_horizon`, `probe_every`:
/// a run recorded before they existed groups with one that measures).
fn strip_seeds(v: serde_json::Value) -> serde_json::Value {
    const DROP: [&str; 10] = [
        "seed",
        "adapter",
        "git_revision",
        "from_config",
        "lift_version",
        "backend",
        "data",
        "policy",
        "drift_horizon",
        "probe_every",
    ];
    match v {
        serde_json::Value::Object(m) => m
            .into_iter()
            .filter(|(k, _)| !DROP.contains(&k.as_str()))
            .map(|(k, x)| (k, strip_seeds(x)))
            .collect(),
        x => x,
    }
}

/// One figure: curves of `tags` against `x`.
#[derive(Clone, Debug)]
pub struct FigureSpec {
    pub name: &'static str,
    pub title: &'static str,
    pub x: &'static str,
    pub x_label: &'static str,
    pub y_label: &'static str,
    pub tags: &'static [(&'static str, &'static str)],
    pub log_y: bool,
}

const fn fig(
    name: &'static str,
    title: &'static str,
    x: &'static str,
    x_label: &'static str,
    y_label: &'static str,
    tags: &'static [(&'static str, &'static str)],
) -> FigureSpec {
    FigureSpec { name, title, x, x_label, y_label, tags, log_y: false }
}

const RETURN: &[(&str, &str)] =
    &[("eval/mean_return", "evaluation"), ("recent_return", "training (last 100)")];
const LENGTH: &[(&str, &str)] = &[("eval/mean_length", "evaluation")];
const TRACK: &[(&str, &str)] =
    &[("eval/lin_vel_error", "|v_xy| error (m/s)"), ("eval/ang_vel_error", "|ω_z| error (rad/s)")];
const LOSSES: &[(&str, &str)] = &[
    ("losses/critic", "critic"),
    ("losses/actor", "actor"),
    ("losses/policy", "policy (PPO)"),
    ("losses/value", "value (PPO)"),
];
const ALPHA: &[(&str, &str)] = &[("losses/alpha_value", "α")];
const SPS: &[(&str, &str)] = &[("env_steps_per_s", "env-steps/s")];
const SPEED: &[(&str, &str)] = &[
    ("eval_fixed/mean_forward_speed", "at the fixed command (--eval-speed)"),
    ("eval/mean_forward_speed", "under random commands"),
];

/// The figures of a run kind.
pub fn figures(kind: RunKind) -> Vec<FigureSpec> {
    match kind {
        RunKind::Pretrain => {
            let (s, t) = ("env_steps", "wallclock_s");
            let (sl, tl) = ("env steps", "wall-clock (s)");
            vec![
                fig("return", "Return", s, sl, "mean return", RETURN),
                fig("return_wallclock", "Return", t, tl, "mean return", RETURN),
                fig("episode_length", "Episode length", s, sl, "control steps", LENGTH),
                fig("episode_length_wallclock", "Episode length", t, tl, "control steps", LENGTH),
                fig("tracking", "Velocity tracking error (evaluation)", s, sl, "error", TRACK),
                fig("tracking_wallclock", "Velocity tracking error (evaluation)", t, tl, "error", TRACK),
                fig("forward_speed", "Forward speed (evaluation)", t, tl, "m/s", SPEED),
                fig("losses", "Losses", s, sl, "loss", LOSSES),
                FigureSpec { log_y: true, ..fig("alpha", "Temperature α", s, sl, "α", ALPHA) },
                fig("throughput", "Throughput", s, sl, "env-steps/s", SPS),
            ]
        }
        RunKind::WorldModel => vec![
            fig(
                "nll",
                "World model NLL",
                "epoch",
                "epoch",
                "NLL",
                &[("train_nll", "training"), ("holdout_nll", "held out")],
            ),
            FigureSpec {
                log_y: true,
                ..fig(
                    "holdout_mse",
                    "Held-out MSE (normalized)",
                    "epoch",
                    "epoch",
                    "MSE",
                    &[("holdout_mse/0", "member 0")],
                )
            },
        ],
        RunKind::Finetune => vec![
            fig(
                "return",
                "Finetuning return",
                "env_steps",
                "target env steps",
                "mean return",
                &[("eval/mean_return", "evaluation"), ("collect_return", "collection")],
            ),
            fig("episode_length", "Episode length", "env_steps", "target env steps", "control steps", LENGTH),
            fig(
                "forward_speed",
                "Forward speed (evaluation)",
                "env_steps",
                "target env steps",
                "m/s",
                &[("eval/mean_forward_speed", "evaluation")],
            ),
            fig("losses", "Losses", "env_steps", "target env steps", "loss", LOSSES),
            fig(
                "rollout",
                "Imagined rollouts",
                "env_steps",
                "target env steps",
                "mean reward",
                &[("rollout/mean_reward", "mean reward")],
            ),
        ],
    }
}

/// A curve: mean over a group's runs, with the spread (± one standard deviation) where there
/// are several.
#[derive(Clone, Debug)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub band: Option<Vec<(f64, f64, f64)>>,
}

/// Linear interpolation of `pts` (sorted by x) at `x`, None outside its range.
fn interp(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = pts.partition_point(|p| p.0 < x);
    if i < pts.len() && pts[i].0 == x {
        return Some(pts[i].1);
    }
    if i == 0 || i == pts.len() {
        return None;
    }
    let ((x0, y0), (x1, y1)) = (pts[i - 1], pts[i]);
    Some(y0 + (y1 - y0) * (x - x0) / (x1 - x0))
}

/// The (x, y) points of `tag` in a run, x ascending.
pub fn series(run: &RunCurves, x: &str, tag: &str) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = run
        .records
        .iter()
        .filter_map(|r| Some((*r.get(x)?, *r.get(tag)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|b, a| a.0 == b.0);
    pts
}

/// Mean and spread of several runs' points of one tag: at the first run's x values, over the
/// runs that cover them.
pub fn aggregate(runs: &[Vec<(f64, f64)>]) -> (Vec<(f64, f64)>, Option<Vec<(f64, f64, f64)>>) {
    let Some(base) = runs.iter().find(|r| !r.is_empty()) else { return (vec![], None) };
    if runs.len() == 1 {
        return (base.clone(), None);
    }
    let mut mean = Vec::new();
    let mut band = Vec::new();
    for &(x, _) in base {
        let ys: Vec<f64> = runs.iter().filter_map(|r| interp(r, x)).collect();
        let m = ys.iter().sum::<f64>() / ys.len() as f64;
        let sd = (ys.iter().map(|y| (y - m).powi(2)).sum::<f64>() / ys.len() as f64).sqrt();
        mean.push((x, m));
        band.push((x, m - sd, m + sd));
    }
    (mean, Some(band))
}

/// Image format of the figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

pub const SIZE: (u32, u32) = (800, 500);

/// The series colours, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    spec: &FigureSpec,
    curves: &[Curve],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let all = curves.iter().flat_map(|c| {
        c.points
            .iter()
            .map(|p| (p.0, p.1))
            .chain(c.band.iter().flatten().flat_map(|b| [(b.0, b.1), (b.0, b.2)]))
    });
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all.filter(|(_, y)| !spec.log_y || *y > 0.0) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        (x0, x1) = (x0 - 0.5, x1 + 0.5);
    }
    if y1 - y0 < 1e-12 * y1.abs().max(1.0) {
        let d = 0.5 * y0.abs().max(1e-3);
        (y0, y1) = (y0 - d, y1 + d);
    }
    let pad = 0.05 * (y1 - y0);
    let mut builder = ChartBuilder::on(&root);
    builder.caption(spec.title, ("sans-serif", 22)).margin(14).x_label_area_size(44).y_label_area_size(70);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(spec.x_label)
                .y_desc(spec.y_label)
                .label_style(("sans-serif", 14))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(e)?;
            for (i, c) in curves.iter().enumerate() {
                let col = PALETTE[i % PALETTE.len()];
                if let Some(b) = &c.band {
                    let mut poly: Vec<(f64, f64)> = b.iter().map(|p| (p.0, p.2)).collect();
                    poly.extend(
                        b.iter().rev().map(|p| (p.0, p.1.max(if spec.log_y { y0 } else { f64::MIN }))),
                    );
                    chart
                        .draw_series(std::iter::once(Polygon::new(poly, col.mix(0.18).filled())))
                        .map_err(e)?;
                }
                let pts: Vec<(f64, f64)> =
                    c.points.iter().copied().filter(|p| !spec.log_y || p.1 > 0.0).collect();
                let line = LineSeries::new(pts.clone(), col.stroke_width(2));
                chart
                    .draw_series(line)
                    .map_err(e)?
                    .label(c.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
                if pts.len() <= 40 {
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, col.filled()))).map_err(e)?;
                }
            }
            if !curves.is_empty() {
                chart
                    .configure_series_labels()
                    .label_font(("sans-serif", 14))
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(180, 180, 180))
                    .position(SeriesLabelPosition::LowerRight)
                    .draw()
                    .map_err(e)?;
            }
        }};
    }
    if spec.log_y {
        let (lo, hi) = (y0.max(1e-12) / 1.2, y1.max(1e-12) * 1.2);
        finish!(builder.build_cartesian_2d(x0..x1, (lo..hi).log_scale()).map_err(e)?);
    } else {
        finish!(builder.build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad)).map_err(e)?);
    }
    root.present().map_err(e)
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bundled font is valid; a failure here would be a build defect.
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            panic!("the bundled font assets/fonts/DejaVuSans.ttf does not parse");
        }
    });
}

/// One figure to `path` as PNG or SVG (written atomically).
pub fn render(spec: &FigureSpec, curves: &[Curve], format: Format, path: &Path) -> Result<(), PlotError> {
    let out = |what: String| PlotError::Output { path: path.to_path_buf(), what };
    // Text layout needs the font's metrics in both formats.
    register_font();
    let bytes = match format {
        Format::Svg => {
            let mut s = String::new();
            draw(SVGBackend::with_string(&mut s, SIZE).into_drawing_area(), spec, curves).map_err(out)?;
            s.into_bytes()
        }
        Format::Png => {
            let (w, h) = SIZE;
            let mut rgb = vec![0u8; (w * h * 3) as usize];
            draw(BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(), spec, curves)
                .map_err(out)?;
            encode_png(&rgb, w, h).map_err(|e| out(e.to_string()))?
        }
    };
    crate::io::write_atomic(path, &bytes).map_err(|e| out(e.to_string()))
}

/// RGB8 pixels as a PNG file's bytes.
pub fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header()?;
        wr.write_image_data(rgb)?;
    }
    Ok(out)
}

/// What `plot_runs` wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Written {
    pub figure: String,
    pub path: PathBuf,
    pub curves: usize,
}

/// Where `plot_runs` draws: every figure into a directory (`<figure>.<format>` each), or one
/// named figure into one file.
#[derive(Clone, Copy, Debug)]
pub enum Target<'a> {
    Dir(&'a Path),
    File { path: &'a Path, figure: &'a str },
}

/// The names of the figures `kind` draws (when their data is there).
pub fn figure_names(kind: RunKind) -> Vec<&'static str> {
    let mut v: Vec<&str> = figures(kind).iter().map(|f| f.name).collect();
    if kind == RunKind::WorldModel {
        v.push("error_vs_horizon");
    }
    v
}

/// Group `runs` (seeds of one setting together), draw every figure of their kind into
/// `out_dir` (which must exist) and return what was written. Runs of different kinds cannot
/// share figures and are refused.
pub fn plot_runs(runs: &[RunCurves], out_dir: &Path, format: Format) -> Result<Vec<Written>, PlotError> {
    plot_to(runs, Target::Dir(out_dir), format)
}

/// `plot_runs` into `target`: a directory, or one figure (by name) into one file, which is an
/// error when the runs' kind has no such figure or no data for it.
pub fn plot_to(runs: &[RunCurves], target: Target<'_>, format: Format) -> Result<Vec<Written>, PlotError> {
    let (out_dir, only) = match target {
        Target::Dir(d) => (d, None),
        Target::File { path, figure } => (
            path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")),
            Some((path, figure)),
        ),
    };
    let first = runs.first().ok_or_else(|| input(out_dir, "no runs given"))?;
    if let Some((path, name)) = only
        && !figure_names(first.kind).contains(&name)
    {
        return Err(input(
            path,
            format!(
                "no figure `{name}` for {:?} runs (one of {})",
                first.kind,
                figure_names(first.kind).join(", ")
            ),
        ));
    }
    let file_for = |name: &str, ext: &str| -> Option<PathBuf> {
        match only {
            Some((path, want)) => (want == name).then(|| path.to_path_buf()),
            None => Some(out_dir.join(format!("{name}.{ext}"))),
        }
    };
    if let Some(r) = runs.iter().find(|r| r.kind != first.kind) {
        return Err(input(
            &r.dir,
            format!("a {:?} run cannot share figures with {:?} runs", r.kind, first.kind),
        ));
    }
    if !out_dir.is_dir() {
        return Err(PlotError::Output {
            path: out_dir.to_path_buf(),
            what: "no such directory (create it first)".into(),
        });
    }
    // Groups in first-appearance order.
    let mut groups: Vec<Vec<&RunCurves>> = Vec::new();
    for r in runs {
        match groups.iter_mut().find(|g| g[0].group_key == r.group_key) {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    let label_of = |g: &[&RunCurves]| {
        let name = g[0]
            .dir
            .file_name()
            .map_or_else(|| g[0].dir.display().to_string(), |n| n.to_string_lossy().into());
        if g.len() > 1 { format!("{name} ({} seeds)", g.len()) } else { name }
    };
    let ext = if format == Format::Png { "png" } else { "svg" };
    let mut written = Vec::new();
    for spec in figures(first.kind) {
        let Some(path) = file_for(spec.name, ext) else { continue };
        let mut curves = Vec::new();
        for g in &groups {
            for &(tag, what) in spec.tags {
                let per_run: Vec<Vec<(f64, f64)>> = g.iter().map(|r| series(r, spec.x, tag)).collect();
                let (points, band) = aggregate(&per_run);
                if points.is_empty() {
                    continue;
                }
                let label = if groups.len() > 1 {
                    format!("{} · {what}", label_of(g))
                } else if g.len() > 1 {
                    format!("{what} ({} seeds, ± 1 s.d.)", g.len())
                } else {
                    what.to_string()
                };
                curves.push(Curve { label, points, band });
            }
        }
        if curves.is_empty() {
            continue;
        }
        render(&spec, &curves, format, &path)?;
        written.push(Written { figure: spec.name.into(), path, curves: curves.len() });
    }
    let horizon_path = file_for("error_vs_horizon", ext);
    if first.kind == RunKind::WorldModel
        && let Some(path) = horizon_path
    {
        let mut curves = Vec::new();
        for g in &groups {
            let per_run: Vec<Vec<(f64, f64)>> = g
                .iter()
                .filter_map(|r| r.horizon_mse.as_ref())
                .map(|h| h.iter().enumerate().map(|(i, &y)| ((i + 1) as f64, y)).collect())
                .collect();
            let (points, band) = aggregate(&per_run);
            if !points.is_empty() {
                curves.push(Curve { label: label_of(g), points, band });
            }
        }
        if !curves.is_empty() {
            let spec = FigureSpec {
                log_y: true,
                ..fig(
                    "error_vs_horizon",
                    "Held-out error vs horizon (last epoch)",
                    "h",
                    "prediction step h",
                    "MSE (normalized)",
                    &[],
                )
            };
            render(&spec, &curves, format, &path)?;
            written.push(Written { figure: spec.name.into(), path, curves: curves.len() });
        }
    }
    if let Some((path, name)) = only
        && written.is_empty()
    {
        return Err(input(path, format!("the runs have no data for figure `{name}`")));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeds and measurement-only settings do not split a setting; a learning setting does.
    #[test]
    fn runs_group_by_their_learning_settings() {
        let key = |v: serde_json::Value| strip_seeds(v).to_string();
        let a = serde_json::json!({"seed": 0, "finetune": {"seed": 0, "real_samples": 300}});
        let b =
            serde_json::json!({"seed": 2, "finetune": {"seed": 2, "real_samples": 300, "drift_horizon": 20}});
        let c = serde_json::json!({"seed": 0, "finetune": {"seed": 0, "real_samples": 2710}});
        assert_eq!(key(a.clone()), key(b));
        assert_ne!(key(a), key(c));
    }

    #[test]
    fn interpolation_and_seed_aggregation_match_hand_values() {
        let a = vec![(0.0, 0.0), (2.0, 2.0), (4.0, 4.0)];
        let b = vec![(0.0, 2.0), (4.0, 6.0)];
        assert_eq!(interp(&b, 2.0), Some(4.0));
        assert_eq!(interp(&b, 5.0), None);
        let (mean, band) = aggregate(&[a, b]);
        assert_eq!(mean, vec![(0.0, 1.0), (2.0, 3.0), (4.0, 5.0)]);
        // Two values 2 apart: standard deviation 1.
        assert_eq!(band.unwrap()[1], (2.0, 2.0, 4.0));
    }

    #[test]
    fn a_rising_curve_is_drawn_rising_in_the_png() {
        let dir = std::env::temp_dir().join(format!("lift-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.png");
        let spec = fig("f", "test", "x", "x", "y", &[]);
        let points: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, i as f64 * 2.0)).collect();
        render(&spec, &[Curve { label: "rise".into(), points, band: None }], Format::Png, &path).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), SIZE);
        let c = PALETTE[0];
        let (w, h) = (info.width as usize, info.height as usize);
        // Rows of the curve's colour in the left and right fifths of the image.
        let rows_in = |x_lo: usize, x_hi: usize| -> Vec<usize> {
            (0..h)
                .filter(|&y| {
                    (x_lo..x_hi).any(|x| {
                        let p = &buf[(y * w + x) * 3..(y * w + x) * 3 + 3];
                        p == [c.0, c.1, c.2]
                    })
                })
                .collect()
        };
        let (left, right) = (rows_in(w / 8, w / 4), rows_in(3 * w / 4, 7 * w / 8));
        assert!(!left.is_empty() && !right.is_empty(), "the curve is drawn on both sides");
        let mean = |v: &[usize]| v.iter().sum::<usize>() as f64 / v.len() as f64;
        assert!(
            mean(&left) > mean(&right) + 100.0,
            "rising: lower on the left (larger row) than on the right"
        );
        // Text is drawn (the bundled font): dark pixels outside the plot's lines exist.
        assert!(buf.chunks(3).filter(|p| p[0] < 60 && p[1] < 60 && p[2] < 60).count() > 500);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
