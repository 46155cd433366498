//! `erasure kick-response [SCENARIO] [--out FILE.h5] [--json]`: the impulse calibrated from
//! test-particle flybys (issue 10 item 3; `orbit::kick_response`). Owned by the calibration work.
//!
//! [`compute`] is the pure function of a `Scenario` (the report layer of this command); this
//! file turns its [`KickResponse`] into a table, JSON (with a top-level `provenance`) or HDF5.

use crate::commands::flyby::flyby_host;
use crate::orbit::grid::log_spaced;
use crate::orbit::kick_response::{
    FrameResponse, KickResponse, ResponseSpec, flux_weighted_speed_quantile, measure_response,
    speed_quantiles,
};
use crate::output::stdout::emit;
use crate::output::table::Table;
use crate::scenario::Scenario;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// HDF5 output file (never overwritten: an existing file is an error).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// What produced a result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Provenance {
    pub command_line: String,
    pub version: String,
    pub git_commit: String,
    pub seed: u64,
    pub scenario_source: String,
    pub scenario_toml: String,
}

impl Provenance {
    pub fn of(s: &Scenario, command_line: String) -> Self {
        Self {
            command_line,
            version: crate::provenance::VERSION.to_string(),
            git_commit: crate::provenance::GIT_COMMIT.to_string(),
            seed: s.seed,
            scenario_source: s.source.clone(),
            scenario_toml: s.resolved_toml(),
        }
    }
}

/// The JSON document: provenance, then the result's fields.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report<'a> {
    pub provenance: Provenance,
    #[serde(flatten)]
    pub result: &'a KickResponse,
}

/// The measurement set-up of `s`: the flyby star and host of DESIGN.md 2.6 (with
/// `[kick_response] speed_offset_km_s`), the population's profile and speed law, the grid.
pub fn spec(s: &Scenario) -> anyhow::Result<ResponseSpec> {
    let (host, resonance, _) = flyby_host(s)?;
    let k = &s.kick_response;
    let r = s.halo().v0 / s.bar.pattern_speed;
    let population = s.population();
    let quantiles = speed_quantiles(k.speeds);
    let speeds = quantiles
        .iter()
        .map(|&p| flux_weighted_speed_quantile(&population.velocities, p))
        .collect();
    let b_max = population.max_impact_parameter;
    if k.impact_parameter_min > b_max {
        anyhow::bail!(
            "kick_response.impact_parameter_min_kpc = {} is above subhaloes.max_impact_parameter_kpc = {b_max}",
            k.impact_parameter_min
        );
    }
    Ok(ResponseSpec {
        star_speed: host.halo.circular_velocity(r) + k.speed_offset,
        host,
        resonance,
        star_radius: r,
        profile: population.profile,
        velocities: population.velocities,
        masses: log_spaced(k.mass_min, k.mass_max, k.masses),
        impact_parameters: log_spaced(k.impact_parameter_min, b_max, k.impact_parameters),
        speed_quantiles: quantiles,
        speeds,
        samples: k.samples,
        crossing_times: k.crossing_times,
        tolerance: k.tolerance,
        seed: s.seed,
    })
}

/// The response of scenario `s` (pure; `tick` once per flyby, for a progress bar).
pub fn compute(s: &Scenario, tick: &(dyn Fn() + Sync)) -> anyhow::Result<KickResponse> {
    Ok(measure_response(&spec(s)?, tick)?)
}

fn frame_table(fr: &FrameResponse, title: &str) -> String {
    let mut t = Table::new(&[
        "M [M_sun]",
        "b [kpc]",
        "u [km/s]",
        "b/u [Gyr]",
        "slope",
        "+-",
        "scatter",
        "R",
        "+-",
        "R_energy",
        "+-",
        "meas/imp",
        "rms impulse [kpc km/s]",
    ])
    .titled(title);
    for c in &fr.cells {
        t.push_row([
            format!("{:.2e}", c.mass_msun),
            format!("{:.3}", c.impact_parameter_kpc),
            format!("{:.1}", c.speed_km_s),
            format!("{:.4}", c.crossing_time_gyr),
            format!("{:.4}", c.slope),
            format!("{:.4}", c.slope_error),
            format!("{:.3}", c.scatter),
            format!("{:.4}", c.response),
            format!("{:.4}", c.response_error),
            format!("{:.4}", c.response_energy),
            format!("{:.4}", c.response_energy_error),
            format!("{:.3}", c.measurement_slope),
            format!("{:.4e}", c.rms_impulse_kpc_km_s),
        ]);
    }
    let mut out = t.to_string();
    for f in &fr.adiabatic_fits {
        out.push_str(&format!(
            "  (1 + (omega b/u)^2)^(-gamma), omega = {} = {:.2} km/s/kpc: gamma = {:.3} +- {:.3}, chi^2/dof = {:.3} over {} cells\n",
            f.frequency, f.omega_km_s_kpc, f.gamma, f.gamma_error, f.chi2_per_dof, f.cells_used
        ));
    }
    out
}

fn text(r: &KickResponse, s: &Scenario, seconds: f64) -> String {
    let mut out = format!(
        "Kick response ({}): {} x {} x {} cells (M, b, u) x {} flybys, both frames, in {:.1} s\n\
         star r = {:.3} kpc, v = {:.2} km/s; tau_lib = {:.4} Gyr ({}); P_r = {:.4} Gyr; K = {} crossing times; DOP853 tolerance {:e}\n\
         speeds at flux-weighted quantiles {:?}\n",
        s.source,
        r.masses_msun.len(),
        r.impact_parameters_kpc.len(),
        r.speeds_km_s.len(),
        r.samples_per_cell,
        seconds,
        r.star_radius_kpc,
        r.star_speed_km_s,
        r.libration_period_gyr,
        if r.libration_period_measured {
            "measured"
        } else {
            "model"
        },
        r.radial_period_gyr,
        r.crossing_times,
        r.tolerance,
        r.speed_quantiles,
    );
    out.push_str(&frame_table(
        &r.inertial,
        "Inertial frame (Galactic centre fixed), against the star's impulse",
    ));
    out.push_str(&frame_table(
        &r.galactic_centre,
        "Galactic-centre frame, against the tidal impulse",
    ));
    out.push_str(&format!(
        "Definition: {}\nApproximations: {}\n",
        r.definition, r.approximations
    ));
    out
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    if let Some(path) = &args.out {
        if path.exists() {
            anyhow::bail!(
                "--out {}: the file exists; choose another name or remove it",
                path.display()
            );
        }
        crate::output::h5file::check_writable(path)?;
    }
    let s = crate::scenario::load(args.scenario.as_deref())?;
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let k = &s.kick_response;
    let total = (2 * k.masses * k.impact_parameters * k.speeds * k.samples) as u64;
    let pb = std::io::stderr().is_terminal().then(|| {
        let pb = indicatif::ProgressBar::with_draw_target(
            Some(total),
            indicatif::ProgressDrawTarget::stderr(),
        );
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} flybys, eta {eta}")
                .expect("valid template"),
        );
        pb
    });
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let started = std::time::Instant::now();
    let result = compute(&s, &tick)?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    if args.json {
        let report = Report {
            provenance: Provenance::of(&s, command_line.clone()),
            result: &result,
        };
        emit(&(serde_json::to_string_pretty(&report)? + "\n"))?;
    } else {
        emit(&text(&result, &s, seconds))?;
    }
    if let Some(path) = &args.out {
        crate::output::kick_response_hdf5::write(
            path,
            &result,
            s.seed,
            &s.resolved_toml(),
            &command_line,
        )?;
        if !args.json {
            emit(&format!("Wrote {}\n", path.display()))?;
        }
    }
    Ok(())
}
