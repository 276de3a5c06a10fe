//! Open-loop multi-step error of a world model on logged transitions: from each window's first
//! state the model predicts `H_max` steps with the logged actions, feeding its own mean back
//! in; the error against the logged states at each requested horizon is reported per feature
//! group in physical units (RMSE over entries and windows) and as the MSE in the normalized
//! row space. Only windows without a done or non-finite row over `H_max` steps count.

use burn::tensor::{Device, Tensor, TensorData};

use super::data::{Field, Transitions};
use super::model::WorldModel;
use super::{WmCodec, WmError};

/// The feature groups of `lift wm eval`'s errors, by world-model layout field.
pub const GROUPS: [(&str, &str); 7] = [
    ("gravity", "ACTOR_GRAVITY"),
    ("angular_velocity", "ACTOR_GYRO"),
    ("joint_positions", "ACTOR_JOINT_POS"),
    ("joint_velocities", "ACTOR_JOINT_VEL"),
    ("base_velocity", "BASE_VEL"),
    ("height", "HEIGHT"),
    ("quaternion", "QUAT"),
];

/// Errors at one horizon.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct HorizonError {
    pub horizon: usize,
    /// RMSE per feature group, physical units (rad, rad/s, m/s, m, unit quaternion).
    pub groups: std::collections::BTreeMap<String, f64>,
    /// MSE over the whole normalized row.
    pub mse_normalized: f64,
    /// Windows whose prediction is not finite at this horizon (a diverged rollout): they are
    /// counted here and left out of the errors above.
    pub diverged: usize,
}

/// The multi-step errors of `model` on `sets` (each one log's consecutive transitions, so no
/// window runs from one log into the next) at `horizons` (sorted, ≥ 1), over at most
/// `max_windows` windows (evenly spaced over all sets). `residual = false` evaluates the known
/// physics alone (physics model). Returns the errors and the windows used.
pub fn multi_step_errors(
    model: &WorldModel,
    codec: &WmCodec,
    sets: &[Transitions],
    horizons: &[usize],
    max_windows: usize,
    residual: bool,
    device: &Device,
) -> Result<(Vec<HorizonError>, usize), WmError> {
    let h_max = *horizons.iter().max().ok_or_else(|| WmError::Config("no horizons given".into()))?;
    let full: Vec<Vec<usize>> = sets
        .iter()
        .map(|t| {
            t.windows(h_max)
                .into_iter()
                .filter(|w| w.mask.iter().all(|&m| m > 0.0))
                .map(|w| w.start)
                .collect()
        })
        .collect();
    let total: usize = full.iter().map(Vec::len).sum();
    if total == 0 {
        return Err(WmError::Data(format!(
            "no window of {h_max} consecutive transitions without a done flag"
        )));
    }
    let stride = total.div_ceil(max_windows.max(1));
    let mut used = 0;
    // Offsets of each group's entries.
    let groups: Vec<(String, usize, usize)> = GROUPS
        .iter()
        .filter_map(|(name, key)| codec.layout.field(key).map(|(o, f)| (name.to_string(), o, f.len)))
        .collect();
    let mut sq = vec![vec![0.0f64; groups.len()]; horizons.len()];
    let mut norm = vec![0.0f64; horizons.len()];
    let mut diverged = vec![0usize; horizons.len()];
    for (t, full) in sets.iter().zip(full) {
        let (d, a) = (t.state_dim, t.action_dim);
        let starts: Vec<usize> = full.into_iter().step_by(stride).collect();
        used += starts.len();
        for chunk in starts.chunks(1000) {
            let b = chunk.len();
            let rows = |k: usize, f: Field| t.gather(f, chunk.iter().map(|&s| s + k * t.envs));
            let mut state: Tensor<2> =
                Tensor::from_data(TensorData::new(rows(0, Field::State), [b, d]), device);
            for k in 0..h_max {
                let action = Tensor::from_data(TensorData::new(rows(k, Field::Action), [b, a]), device);
                let pred = model.predict(state, action, residual)?.mean.detach();
                if let Some(hi) = horizons.iter().position(|&h| h == k + 1) {
                    let p: Vec<f32> = pred
                        .clone()
                        .into_data()
                        .try_to_vec()
                        .map_err(|e| WmError::Numeric(format!("{e:?}")))?;
                    let target = rows(k, Field::NextState);
                    for i in 0..b {
                        let (pr, tr) = (&p[i * d..(i + 1) * d], &target[i * d..(i + 1) * d]);
                        if pr.iter().any(|x| !x.is_finite()) {
                            diverged[hi] += 1;
                            continue;
                        }
                        let (pw, tw): (Vec<f64>, Vec<f64>) =
                            (pr.iter().map(|&x| x as f64).collect(), tr.iter().map(|&x| x as f64).collect());
                        norm[hi] +=
                            pw.iter().zip(&tw).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / d as f64;
                        for (g, (_, at, len)) in groups.iter().enumerate() {
                            for j in 0..*len {
                                let e = codec.raw(&pw, *at, j) - codec.raw(&tw, *at, j);
                                sq[hi][g] += e * e / *len as f64;
                            }
                        }
                    }
                }
                state = pred;
            }
        }
    }
    let n = used as f64;
    let out = horizons
        .iter()
        .enumerate()
        .map(|(hi, &h)| {
            let n = (n as usize - diverged[hi]).max(1) as f64;
            HorizonError {
                horizon: h,
                groups: groups
                    .iter()
                    .enumerate()
                    .map(|(g, (name, _, _))| (name.clone(), (sq[hi][g] / n).sqrt()))
                    .collect(),
                mse_normalized: norm[hi] / n,
                diverged: diverged[hi],
            }
        })
        .collect();
    Ok((out, used))
}

/// An SVG figure of the errors against the horizon: one panel per feature group and one for
/// the normalized MSE, each with the model's curve and, when given, a second curve (the known
/// physics alone). Plain SVG text, no dependency; `lift wm eval` writes it beside its JSON.
pub fn errors_svg(title: &str, model: &[HorizonError], second: Option<(&str, &[HorizonError])>) -> String {
    let mut panels: Vec<String> = GROUPS.iter().map(|(g, _)| g.to_string()).collect();
    panels.push("mse_normalized".into());
    let (cols, pw, ph) = (4usize, 260.0, 190.0);
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (cols as f64 * pw + 20.0, rows as f64 * ph + 60.0);
    let value = |e: &HorizonError, key: &str| {
        if key == "mse_normalized" { Some(e.mse_normalized) } else { e.groups.get(key).copied() }
    };
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"14\">{title}</text>\n\
         <text x=\"10\" y=\"38\" fill=\"#1f77b4\">— model</text>\n"
    );
    if let Some((name, _)) = second {
        out.push_str(&format!("<text x=\"90\" y=\"38\" fill=\"#d62728\">— {name}</text>\n"));
    }
    let h_max = model.iter().map(|e| e.horizon).max().unwrap_or(1) as f64;
    for (i, key) in panels.iter().enumerate() {
        let (x0, y0) = (10.0 + (i % cols) as f64 * pw, 50.0 + (i / cols) as f64 * ph);
        let (px, py, pw2, ph2) = (x0 + 45.0, y0 + 20.0, pw - 65.0, ph - 55.0);
        let mut series: Vec<(&str, Vec<(f64, f64)>)> = vec![(
            "#1f77b4",
            model.iter().filter_map(|e| value(e, key).map(|v| (e.horizon as f64, v))).collect(),
        )];
        if let Some((_, s)) = second {
            series.push((
                "#d62728",
                s.iter().filter_map(|e| value(e, key).map(|v| (e.horizon as f64, v))).collect(),
            ));
        }
        let y_max =
            series.iter().flat_map(|s| s.1.iter().map(|p| p.1)).filter(|v| v.is_finite()).fold(0.0, f64::max);
        let y_max = if y_max > 0.0 { y_max * 1.1 } else { 1.0 };
        out.push_str(&format!(
            "<text x=\"{}\" y=\"{}\">{key}</text>\n<rect x=\"{px}\" y=\"{py}\" width=\"{pw2}\" height=\"{ph2}\" fill=\"none\" stroke=\"#888\"/>\n\
             <text x=\"{}\" y=\"{}\" text-anchor=\"end\">{y_max:.3}</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">0</text>\n\
             <text x=\"{px}\" y=\"{}\">1</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">H = {h_max}</text>\n",
            px,
            y0 + 12.0,
            px - 3.0,
            py + 10.0,
            px - 3.0,
            py + ph2,
            py + ph2 + 14.0,
            px + pw2,
            py + ph2 + 14.0
        ));
        for (color, pts) in &series {
            let to = |(x, y): (f64, f64)| {
                let fx = if h_max > 1.0 { (x - 1.0) / (h_max - 1.0) } else { 0.5 };
                (px + fx * pw2, py + ph2 - (y / y_max).clamp(0.0, 1.0) * ph2)
            };
            let path: Vec<String> =
                pts.iter().map(|&p| to(p)).map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            out.push_str(&format!(
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"2\"/>\n",
                path.join(" ")
            ));
            for &p in pts {
                let (x, y) = to(p);
                out.push_str(&format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"2.5\" fill=\"{color}\"/>\n"));
            }
        }
    }
    out.push_str("</svg>\n");
    out
}
