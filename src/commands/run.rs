//! `erasure run [SCENARIO] [--seed N] [--stars N] [--threads N] [--out FILE.h5] [--json]`:
//! load the scenario, run the encounter Monte Carlo, print the summary (table or JSON), and
//! optionally write the HDF5 file. `--threads` never changes a number in the results.

use crate::montecarlo::encounter::KickModel;
use crate::montecarlo::ensemble::{self, EnsembleSpec, StarRecord};
use crate::montecarlo::hybrid::SamplerChoice;
use crate::montecarlo::star::{Initial, Mode};
use crate::montecarlo::summary::{RunSetup, RunSummary, summarise};
use crate::output::run_json::{kick_name, mode_name, run_json};
use crate::scenario::{self, EnsembleMode, InitialCondition, KickFrame, SamplerKind, Scenario};
use crate::units;
use anyhow::Context;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override `[ensemble] stars`.
    #[arg(long)]
    pub stars: Option<u64>,
    /// Worker threads (never changes a number in the results).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the run to this HDF5 file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// The run's setup from a validated scenario (internal units).
pub fn setup(scenario: &Scenario) -> anyhow::Result<RunSetup> {
    let resonance = scenario.resonance()?;
    let e = &scenario.ensemble;
    Ok(RunSetup {
        resonance,
        population: scenario.population(),
        kick: match scenario.subhaloes.kick {
            KickFrame::FixedCentre => KickModel::FixedCentre,
            KickFrame::Tidal => KickModel::Tidal,
        },
        mode: match e.mode {
            EnsembleMode::Pendulum => Mode::Pendulum,
            EnsembleMode::Free => Mode::Free,
        },
        spec: EnsembleSpec {
            seed: scenario.seed,
            stars: e.stars,
            initial: match e.initial {
                InitialCondition::Centre => Initial::Centre,
                InitialCondition::Island => Initial::Island,
                InitialCondition::Orbit => Initial::Orbit {
                    amplitude: e.libration_amplitude,
                },
            },
            duration: e.duration,
            output_interval: e.output_interval,
        },
        steps_per_libration: e.steps_per_libration,
        sampler: match e.sampler {
            SamplerKind::Exact => SamplerChoice::Exact,
            SamplerKind::Hybrid => SamplerChoice::Hybrid {
                weak_kick_limit: e.weak_kick_limit,
            },
        },
    })
}

/// Run a whole scenario; `progress` is called once per finished star.
pub fn run_scenario(
    setup: &RunSetup,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> anyhow::Result<(Vec<StarRecord>, RunSummary)> {
    let sampler = setup.sampler();
    if let Some(h) = sampler.diagnostics().filter(|h| !h.kurtosis_ok) {
        eprintln!(
            "warning: hybrid sampler: the fourth cumulant of the weak sums changes the escape rate by {:.1e} (> {:.0e}); lower [ensemble] weak_kick_limit ({})",
            h.escape_rate_correction, h.escape_rate_correction_bound, h.weak_kick_limit
        );
    }
    let dynamics = setup.dynamics();
    let records = ensemble::run(&setup.spec, &dynamics, &sampler, threads, progress)
        .context("cannot start the worker threads")?;
    let mut summary = summarise(setup, &records);
    summary.hybrid = sampler.diagnostics().cloned();
    Ok((records, summary))
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let mut scenario = scenario::load(args.scenario.as_deref())?;
    if let Some(seed) = args.seed {
        scenario = scenario.with_seed(seed);
    }
    if let Some(stars) = args.stars {
        anyhow::ensure!(stars >= 1, "--stars must be at least 1");
        scenario.ensemble.stars = stars;
        if let Some(e) = scenario.resolved.ensemble.as_mut() {
            e.stars = Some(stars);
        }
    }
    let threads = args.threads.unwrap_or_else(rayon::current_num_threads);
    anyhow::ensure!(threads >= 1, "--threads must be at least 1");
    let setup = setup(&scenario)?;
    if let Some(out) = &args.out {
        crate::output::hdf5::check_writable(out)?;
    }

    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(setup.spec.stars);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} stars {pos}/{len} [{elapsed_precise} < {eta_precise}] {wide_bar}",
            )
            .expect("a valid template"),
        );
        Some(bar)
    } else {
        None
    };
    let progress = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let (records, summary) = run_scenario(&setup, Some(threads), &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }

    if let Some(out) = &args.out {
        crate::output::hdf5::write_run(out, &summary, &records, &scenario.resolved_toml())?;
    }
    if args.json {
        let mut value = run_json(&summary, threads, scenario.resolved_json());
        value["resonance_provenance"] = scenario.resonance_provenance().into();
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        print_table(&summary, &scenario, threads, args.out.as_ref());
    }
    Ok(())
}

fn print_table(s: &RunSummary, scenario: &Scenario, threads: usize, out: Option<&PathBuf>) {
    let per_gyr = units::per_time_unit_to_per_gyr;
    println!(
        "erasure run: {} ({} stars, seed {}, {} threads, mode {}, kick {})",
        scenario.source,
        s.stars,
        s.seed,
        threads,
        mode_name(s.mode),
        kick_name(s.kick)
    );
    println!("resonance: {}", scenario.resonance_provenance());
    println!(
        "encounters: {} ({:.4e} per star per Myr); Delta I_half = {:.4} kpc km/s; tau_lib = {:.4} Gyr",
        s.encounters,
        units::per_time_unit_to_per_myr(s.encounter_rate),
        s.half_width,
        units::to_gyr(s.libration_period)
    );
    println!(
        "D_II analytic: fixed centre {:.4e}, tidal {:.4e} (+- {:.1e} quadrature) kpc^2 km^2 s^-2 / Gyr; used: {}",
        per_gyr(s.d_analytic_fixed_centre),
        per_gyr(s.d_analytic_tidal),
        per_gyr(s.d_analytic_tidal_error),
        kick_name(s.kick)
    );
    println!(
        "t_diff = {:.4e} Gyr, Delta = (4/pi) tau_lib / t_diff = {:.4e}",
        units::to_gyr(s.diffusion_time),
        s.diffusion_strength
    );
    println!();
    println!(
        "{:>8} {:>22} {:>26} {:>18} {:>18} {:>10} {:>10}",
        "t [Gyr]",
        "dI_rms [kpc km/s]",
        "D_meas [kpc2km2/s2/Gyr]",
        "escaped",
        "untrapped",
        "pred free",
        "pred lib"
    );
    for (k, p) in s.series.iter().enumerate() {
        let lib = s
            .predicted_escaped_libration
            .as_ref()
            .map_or("-".to_string(), |v| format!("{:.4}", v[k]));
        println!(
            "{:>8.3} {:>10.4} +- {:<8.2e} {:>12.4e} +- {:<9.2e} {:>7.4} +- {:<6.4} {:>7.4} +- {:<6.4} {:>10.4} {:>10}",
            units::to_gyr(p.time),
            p.delta_i_rms.value,
            p.delta_i_rms.stderr,
            per_gyr(p.diffusion.value),
            per_gyr(p.diffusion.stderr),
            p.escaped.value,
            p.escaped.stderr,
            p.untrapped.value,
            p.untrapped.stderr,
            s.predicted_escaped_free[k],
            lib
        );
    }
    println!();
    println!(
        "mass bins at the last time (D in kpc^2 km^2 s^-2 / Gyr; kurtosis 0 if Gaussian, +- sqrt(24/N) = {:.2}):",
        (24.0 / s.stars as f64).sqrt()
    );
    println!(
        "{:>10} {:>10} {:>28} {:>12} {:>10}",
        "M_lo", "M_hi", "D_meas", "D_analytic", "kurtosis"
    );
    for b in &s.bins {
        println!(
            "{:>10.2e} {:>10.2e} {:>14.4e} +- {:<10.2e} {:>12.4e} {:>10.2}",
            b.mass_lo,
            b.mass_hi,
            per_gyr(b.d_measured.value),
            per_gyr(b.d_measured.stderr),
            per_gyr(b.d_analytic),
            b.excess_kurtosis
        );
    }
    println!();
    let share = s.single_kick_escape_share;
    println!(
        "single-kick escapes (escaping kick >= {:.3} kpc km/s): {} ",
        s.single_kick_threshold,
        if share.value.is_finite() {
            format!("{:.3} +- {:.3} of escapes", share.value, share.stderr)
        } else {
            "no escapes".into()
        }
    );
    if let Some((star, e)) = s.largest_kick {
        println!(
            "largest kick: star {star}, M = {:.3e} M_sun, b = {:.3} kpc, u = {:.1} km/s, Delta I = {:.4} kpc km/s ({:.3} Delta I_half)",
            e.mass,
            e.impact_parameter,
            e.speed,
            e.delta_i,
            e.delta_i / s.half_width
        );
    }
    if let Some(h) = &s.hybrid {
        println!(
            "hybrid sampler: weak kicks |Delta I| <= L = {:.4} kpc km/s ({} Delta I_half) as Gaussian sums per {:.3} Myr step; strong {:.4e} per star per Myr (proposals {:.4e}, all encounters {:.4e}); the strong set carries {:.3} of D ({} counted as encounters)",
            h.kick_limit_kpc_km_s,
            h.weak_kick_limit,
            h.step_myr,
            h.strong_rate_per_myr,
            h.proposal_rate_per_myr,
            h.total_rate_per_myr,
            h.strong_share_of_d,
            s.encounters
        );
        for d in &h.decades {
            println!(
                "  weak {:>9.2e}..{:<9.2e} M_sun: D_weak {:.4e} of {:.4e} kpc^2 km^2 s^-2 / Gyr, excess kurtosis per step {:.3}, per tau_lib {:.3e}",
                d.mass_lo_msun,
                d.mass_hi_msun,
                d.d_weak_kpc2_km2_s2_per_gyr,
                d.d_total_kpc2_km2_s2_per_gyr,
                d.kurtosis_step,
                d.kurtosis_libration
            );
        }
        println!(
            "  whole weak sum: 2 pi kappa_lib = {:.4}; escape-rate change by its fourth cumulant {:.2e} (required <= {:.0e}: {}); overshoot scale l_4 = {:.4} Delta I_half (approximation, see README)",
            h.kurtosis_turn,
            h.escape_rate_correction,
            h.escape_rate_correction_bound,
            if h.kurtosis_ok {
                "ok"
            } else {
                "WARNING: above the bound, lower weak_kick_limit"
            },
            h.weak_jump_scale_over_half_width
        );
    }
    println!(
        "predictions: 'pred free' = free diffusion between walls at +-Delta I_half; 'pred lib' = J Fokker-Planck (slow-diffusion limit, approximate; numerical error {:.1e})",
        s.libration_numerical_error
    );
    if let Some(path) = out {
        println!("written: {}", path.display());
    }
}
