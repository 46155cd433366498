//! `erasure figures [SCENARIO] [--set KEY=VALUE] [--out DIR] [--quick]`: the paper's figures and
//! the Monte Carlo figures as PNG and SVG, drawn from the same typed reports the JSON outputs
//! carry. Load, compute (`report::figures::all::figure_data` (the analytic reports of the scenario's variants,
//! eight Monte Carlo runs, a flyby grid and map, sampled orbits, a kick-sum distribution,
//! phase-space snapshots and a rare-event run), draw, list what was written. The output
//! directory is checked, and created if absent, before the computation: a read-only file
//! system, a dangling symlink, a file in its place or too little space is refused at once, and
//! so are figures already there unless `--force` (`output::overwrite`).

use crate::output::stdout::emit;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Directory the figures are written to (created if absent, before the computation). One
    /// that already holds erasure figures (fig_*.png, fig_*.svg) is refused before the
    /// computation unless --force, which replaces the figures of the same names; nothing else in
    /// it is touched.
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    #[command(flatten)]
    pub force: super::ForceArg,
    /// Reduced runs (2000 stars per Monte Carlo run instead of 100000 and per rare-event
    /// ensemble instead of 20000, a 20 x 20 flyby grid instead of 40 x 40; about two minutes on
    /// 2 cores); each reduced figure says so.
    #[arg(long)]
    pub quick: bool,
}

/// Every figure's name starts with this (`output::figures`), so the files a run of `figures`
/// would replace are known before the figures are computed.
const FIGURE_PREFIX: &str = "fig_";

/// An upper estimate of what one `figures` run writes, bytes: the 21 figures as PNG and SVG
/// come to 1.0 MB of PNG (validation/figures) and a few MB of SVG; 32 MB leaves room.
const FIGURES_BYTES: u64 = 32_000_000;

/// The erasure figures already in `dir` (names starting with [`FIGURE_PREFIX`], ending in
/// .png or .svg), sorted.
fn existing_figures(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(FIGURE_PREFIX) && (n.ends_with(".png") || n.ends_with(".svg")))
        .collect();
    names.sort();
    names
}

/// Check (and create, if absent) the output directory before any computation (module docs).
fn prepare_directory(dir: &Path) -> anyhow::Result<()> {
    // the figures already there first: that refusal touches nothing (the check below creates
    // and removes a file in the directory)
    let existing = existing_figures(dir);
    if !existing.is_empty() && !crate::output::overwrite::replacing_allowed() {
        anyhow::bail!(
            "--out {}: it already holds {} erasure figure file(s) ({}{}); erasure replaces \
             existing files only when asked: pass --force to replace them, or choose another \
             directory",
            dir.display(),
            existing.len(),
            existing[..existing.len().min(3)].join(", "),
            if existing.len() > 3 { ", ..." } else { "" }
        );
    }
    Ok(crate::output::h5file::check_directory(dir, FIGURES_BYTES)?)
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    args.force.apply();
    let scenario = args.scenario.load(&[])?;
    prepare_directory(&args.out)?;
    let sizes = crate::report::figures::all::FigureSizes::of(args.quick);
    let terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let progress = |label: &str, i: usize, n: usize| {
        if terminal {
            eprintln!(
                "figures: stage {}/{n}: {label} ({:.0} s elapsed)",
                i + 1,
                started.elapsed().as_secs_f64()
            );
        }
    };
    let data = crate::report::figures::all::figure_data(&scenario, &sizes, None, &progress)?;
    let figures = crate::output::figures::figures(&data)?;
    let mut listing = String::new();
    for figure in &figures {
        anyhow::ensure!(
            figure.name.starts_with(FIGURE_PREFIX),
            "figure {}: every figure's name starts with {FIGURE_PREFIX} (the overwrite check \
             relies on it); nothing more was written",
            figure.name
        );
        crate::output::plot::write(figure, &args.out)?;
        for ext in ["png", "svg"] {
            listing.push_str(&format!(
                "written: {}\n",
                args.out.join(format!("{}.{ext}", figure.name)).display()
            ));
        }
    }
    emit(&listing)?;
    Ok(())
}
