//! Validation of the encounter Monte Carlo (issue 3, item 10):
//!
//! ```text
//! cargo run --release --example montecarlo_validation [STARS]     # default 48 stars
//! ```
//!
//! For the fiducial CDM and the 3 and 5 keV WDM scenarios, each with the corotation-normalised
//! bar (the default) and the paper's bar formula as printed, in pendulum mode from the island
//! centre, fixed-centre kicks: the measured escaped fraction (binomial stderr) at 1, 2, 4, 8 Gyr
//! against the free-diffusion series and the J Fokker-Planck (slow-diffusion) prediction;
//! D_measured (per-star kick sums, at 8 Gyr) against the analytic D_II; and, per mass decade,
//! D_measured and D_II and how many escaped stars took their largest kick from that decade.
//! Times are wall-clock on the shared 2-core machine; about 1.5 s per star per scenario.

use erasure::galaxy::BarNormalisation;
use erasure::montecarlo::encounter::{GaussianKicks, decade_edges, mass_bin};
use erasure::montecarlo::ensemble::{self, EnsembleSpec};
use erasure::montecarlo::prediction::{InitialAction, free_survival, libration_escaped_fraction};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics};
use erasure::montecarlo::statistics::time_series;
use erasure::report::run::{run_scenario, setup};
use erasure::resonance::Pendulum;
use erasure::units;
use std::time::Instant;

/// The J Fokker-Planck prediction against the pendulum Monte Carlo where the slow-diffusion
/// limit must hold: Gaussian kicks (sigma = Delta I_half / 200), Delta = 0.04 and 0.01.
fn slow_diffusion_check() -> anyhow::Result<()> {
    println!(
        "## J Fokker-Planck vs pendulum Monte Carlo in the slow-diffusion limit (Gaussian kicks)\n"
    );
    println!("Pendulum |alpha| = 4, epsilon = 1 (Delta I_half = 1, tau_lib = pi); 2000 stars.\n");
    println!("| Delta | initial | t / t_diff | escaped (MC) | J Fokker-Planck | free series |");
    println!("|---|---|---|---|---|---|");
    let pendulum = Pendulum::new(4.0, 1.0);
    let tau = std::f64::consts::PI;
    for delta in [0.04, 0.01] {
        let t_diff = 4.0 / std::f64::consts::PI * tau / delta;
        let d = 4.0 / (2.0 * t_diff); // (2 Delta I_half)^2 / (2 D) = t_diff
        let sigma = 1.0 / 200.0;
        let kicks = GaussianKicks::with_diffusion(d, sigma);
        let dynamics = StarDynamics {
            mode: Mode::Pendulum,
            pendulum,
            max_step: tau / 64.0,
            single_kick_threshold: 0.5,
        };
        for (initial, action) in [
            (Initial::Centre, InitialAction::Centre),
            (Initial::Island, InitialAction::Uniform),
        ] {
            let spec = EnsembleSpec {
                seed: 31,
                stars: 2000,
                initial,
                duration: 0.5 * t_diff,
                output_interval: 0.125 * t_diff,
            };
            let records = ensemble::run(&spec, &dynamics, &kicks, None, &|| {})?;
            let times = spec.output_times();
            let series = time_series(&records, &times);
            let (lib, _) = libration_escaped_fraction(&pendulum, d, action, &times);
            for (k, p) in series.iter().enumerate() {
                let free: f64 = records
                    .iter()
                    .map(|r| 1.0 - free_survival(d, 1.0, r.initial.1, p.time))
                    .sum::<f64>()
                    / records.len() as f64;
                println!(
                    "| {delta} | {initial:?} | {:.3} | {:.4} +- {:.4} | {:.4} | {:.4} |",
                    p.time / t_diff,
                    p.escaped.value,
                    p.escaped.stderr,
                    lib[k],
                    free
                );
            }
        }
    }
    println!();
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let stars: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(48);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let per_gyr = units::per_time_unit_to_per_gyr;
    println!(
        "# Encounter Monte Carlo validation ({stars} stars per scenario, seed from each file)\n"
    );
    slow_diffusion_check()?;
    for file in ["fiducial.toml", "wdm_5kev.toml", "wdm_3kev.toml"] {
        for normalisation in [BarNormalisation::Corotation, BarNormalisation::AsPrinted] {
            let mut scenario = erasure::scenario::load(Some(&root.join(file)))?;
            scenario.bar.normalisation = normalisation;
            scenario.ensemble.stars = stars;
            scenario.ensemble.duration = units::from_gyr(8.0);
            scenario.ensemble.output_interval = units::from_gyr(1.0);
            let s = setup(&scenario)?;
            let start = Instant::now();
            let (records, summary) = run_scenario(&s, None, &|| {})?;
            let secs = start.elapsed().as_secs_f64();
            println!(
                "## {file}, bar {normalisation:?}: Delta I_half = {:.3} kpc km/s, tau_lib = {:.3} Gyr, t_diff = {:.4} Gyr, Delta = {:.3e}; {} encounters in {secs:.0} s\n",
                summary.half_width,
                units::to_gyr(summary.libration_period),
                units::to_gyr(summary.diffusion_time),
                summary.diffusion_strength,
                summary.encounters
            );
            println!(
                "| t [Gyr] | escaped (MC) | free-diffusion series | J Fokker-Planck | untrapped (MC) |"
            );
            println!("|---|---|---|---|---|");
            for (k, p) in summary.series.iter().enumerate() {
                let t = units::to_gyr(p.time);
                if ![1.0, 2.0, 4.0, 8.0].iter().any(|&x| (t - x).abs() < 1e-9) {
                    continue;
                }
                let lib = summary
                    .predicted_escaped_libration
                    .as_ref()
                    .map_or("-".into(), |v| format!("{:.4}", v[k]));
                println!(
                    "| {t:.0} | {:.4} +- {:.4} | {:.4} | {lib} | {:.4} +- {:.4} |",
                    p.escaped.value,
                    p.escaped.stderr,
                    summary.predicted_escaped_free[k],
                    p.untrapped.value,
                    p.untrapped.stderr
                );
            }
            let last = summary.series.last().unwrap();
            println!(
                "\nD_measured(8 Gyr) = {:.4e} +- {:.2e}, D_II = {:.4e} (tidal would be {:.4e}) kpc^2 km^2 s^-2 / Gyr; single-kick share of escapes {:.3} +- {:.3}\n",
                per_gyr(last.diffusion.value),
                per_gyr(last.diffusion.stderr),
                per_gyr(summary.d_analytic),
                per_gyr(summary.d_analytic_tidal),
                summary.single_kick_escape_share.value,
                summary.single_kick_escape_share.stderr
            );
            let mf = &s.population.mass_function;
            let edges = decade_edges(mf.mass_min, mf.mass_max);
            let mut largest_in = vec![0u64; edges.len() - 1];
            for r in records.iter().filter(|r| r.last.escaped) {
                largest_in[mass_bin(&edges, r.last.largest_kick.mass)] += 1;
            }
            println!(
                "| M [M_sun] | D_measured | D_II | kurtosis | escaped stars whose largest kick is here |"
            );
            println!("|---|---|---|---|---|");
            for (b, n) in summary.bins.iter().zip(&largest_in) {
                println!(
                    "| {:.0e}..{:.0e} | {:.3e} +- {:.2e} | {:.3e} | {:.2} | {n} |",
                    b.mass_lo,
                    b.mass_hi,
                    per_gyr(b.d_measured.value),
                    per_gyr(b.d_measured.stderr),
                    per_gyr(b.d_analytic),
                    b.excess_kurtosis
                );
            }
            println!();
        }
    }
    Ok(())
}
