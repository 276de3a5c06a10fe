//! `lift plot`: PNG or SVG figures of one or more runs' metrics.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use lift::plot::{Format, load_run, plot_runs};

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Run directories (comma-separated or repeated) of one kind: pretraining, world-model
    /// training or finetuning. Runs that differ only in their seed are drawn as mean ± s.d.
    #[arg(long, value_delimiter = ',', required = true)]
    run: Vec<PathBuf>,
    /// Directory for the figures (created if its parent exists; default: the first run's
    /// `plots`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// png or svg.
    #[arg(long, default_value = "png")]
    format: String,
}

pub fn run(args: PlotArgs) -> Result<()> {
    let format = match args.format.as_str() {
        "png" => Format::Png,
        "svg" => Format::Svg,
        f => bail!("--format {f}: expected png or svg"),
    };
    let runs = args
        .run
        .iter()
        .map(|d| load_run(d).with_context(|| format!("--run {}", d.display())))
        .collect::<Result<Vec<_>>>()?;
    let out = args.out.clone().unwrap_or_else(|| args.run[0].join("plots"));
    if !out.is_dir() {
        match out.parent().filter(|p| !p.as_os_str().is_empty() && !p.is_dir()) {
            Some(p) => {
                bail!("--out {}: directory {} does not exist (create it first)", out.display(), p.display())
            }
            None => std::fs::create_dir(&out).with_context(|| format!("--out {}", out.display()))?,
        }
    }
    let written = plot_runs(&runs, &out, format).with_context(|| format!("--out {}", out.display()))?;
    for w in &written {
        eprintln!("{} ({} curves)", w.path.display(), w.curves);
    }
    println!("{}", serde_json::to_string(&written)?);
    Ok(())
}
