//! `erasure flyby`, `flyby-grid`, `flyby-map`, `ferrers-fit`: load the scenario, compute the
//! report (`report::flyby`, `flyby_grid`, `flyby_map`, `ferrers_fit`), render it (JSON with its
//! provenance, or text from `output::table`), print it, and only then write the HDF5 file if
//! `--out` asked for one (so a failed write loses nothing else). No file is written without
//! `--out`.

use super::ScenarioArgs;
use crate::output::flyby_hdf5;
use crate::output::stdout::emit;
use crate::output::table;
use crate::provenance::{Provenance, json_with_provenance};
use crate::report::ferrers_fit::FitOptions;
use crate::scenario::Scenario;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct FlybyArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct GridArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the grid to this HDF5 file (none without it). An existing file is refused before
    /// the orbits unless --force (a checkpoint, part or scenario file never).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: super::ForceArg,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Override `[flyby] geometry` ("vertical" or "in_plane"): a shorthand for
    /// `--set flyby.geometry=...`, recorded in the resolved scenario.
    #[arg(long)]
    pub geometry: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Optional HDF5 output file. An existing file is refused before the orbits unless
    /// --force (a checkpoint, part or scenario file never).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: super::ForceArg,
}

#[derive(Debug, clap::Args)]
pub struct FerrersFitArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also fit the axis ratios b/a and c/a (weakly constrained by a major-axis force).
    #[arg(long)]
    pub fit_axis_ratios: bool,
    /// Inner radius of the fit along the major axis, kpc (default: r_b, outside the region
    /// R < 2 r_b/3 where the analytic quadrupole pushes outward and no mass can follow it).
    #[arg(long)]
    pub r_min_kpc: Option<f64>,
    /// Outer radius of the fit along the major axis, in units of r_CR = v0/Omega_p.
    #[arg(long, default_value_t = 1.5)]
    pub r_max_over_corotation: f64,
}

/// The report as JSON with its provenance, or as text.
fn render<R: serde::Serialize>(
    json: bool,
    scenario: &Scenario,
    report: &R,
    text: impl FnOnce(&R) -> String,
) -> anyhow::Result<String> {
    Ok(if json {
        json_with_provenance(&Provenance::of(scenario), report)?
    } else {
        text(report)
    })
}

pub fn execute_flyby(args: FlybyArgs) -> anyhow::Result<()> {
    let s = args.scenario.load(&[])?;
    let report = crate::report::flyby(&s)?;
    emit(&render(args.json, &s, &report, table::flyby_text)?)?;
    Ok(())
}

pub fn execute_grid(args: GridArgs) -> anyhow::Result<()> {
    // `--geometry` is a shorthand for `--set flyby.geometry=...` (checked as the file's key is).
    let geometry = args.geometry.iter().map(|g| super::Shorthand {
        flag: "--geometry",
        key: "flyby.geometry",
        value: toml::Value::String(g.clone()),
    });
    args.force.apply();
    let s = args.scenario.load(&geometry.collect::<Vec<_>>())?;
    let g = &s.flyby.grid;
    // Refuse a bad output path (or the scenario file itself) before the orbits, not after them.
    if let Some(path) = &args.out {
        let points = (g.masses * g.impact_parameters * g.speeds) as u64;
        let values = points * (s.flyby.delays.len() as u64 * 3 + 3);
        let estimate = crate::output::h5file::estimated_size(values, 16, 8192);
        crate::output::h5file::check_output(path, estimate)?;
    }
    let pb = super::common::count_bar((g.masses * g.impact_parameters * g.speeds) as u64, "points");
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let mut report = crate::report::flyby_grid(&s, &tick)?;
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    report.out = args.out.as_ref().map(|p| p.display().to_string());
    emit(&render(args.json, &s, &report, table::flyby_grid_text)?)?;
    if let Some(path) = &args.out {
        flyby_hdf5::write_grid(path, &report, &Provenance::of(&s))?;
    }
    Ok(())
}

pub fn execute_map(args: MapArgs) -> anyhow::Result<()> {
    args.force.apply();
    let s = args.scenario.load(&[])?;
    let m = &s.flyby.map;
    // Refuse a bad output path (or the scenario file itself) before the orbits, not after them:
    // four (M, r_s) tables, the two axes and r_s(M), in 7 datasets.
    if let Some(path) = &args.out {
        let values = (4 * m.masses * m.scale_radii + 2 * m.masses + m.scale_radii) as u64;
        let estimate = crate::output::h5file::estimated_size(values, 7, 8192);
        crate::output::h5file::check_output(path, estimate)?;
    }
    let pb = super::common::count_bar((m.masses * m.scale_radii) as u64, "points");
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let mut report = crate::report::flyby_map(&s, &tick)?;
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    report.out = args.out.as_ref().map(|p| p.display().to_string());
    emit(&render(args.json, &s, &report, table::flyby_map_text)?)?;
    if let Some(path) = &args.out {
        flyby_hdf5::write_map(path, &report, &Provenance::of(&s))?;
    }
    Ok(())
}

pub fn execute_ferrers_fit(args: FerrersFitArgs) -> anyhow::Result<()> {
    let s = args.scenario.load(&[])?;
    let options = FitOptions {
        fit_axis_ratios: args.fit_axis_ratios,
        r_min: args.r_min_kpc,
        r_max_over_corotation: args.r_max_over_corotation,
    };
    let report = crate::report::ferrers_fit(&s, &options)?;
    emit(&render(args.json, &s, &report, table::ferrers_fit_text)?)?;
    Ok(())
}
