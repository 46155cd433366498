//! Validation of the encounter Monte Carlo:
//!
//! ```text
//! cargo run --release --example montecarlo_validation [STARS]     # default 48 stars
//! ```
//!
//! For the fiducial CDM and the 3 and 5 keV WDM scenarios, each with the corotation-normalised
//! bar (the default) and the paper's bar formula as printed, in pendulum mode from the island
//! centre, fixed-centre kicks: the measured escaped fraction (binomial stderr and Clopper-Pearson
//! 68% interval) at 1, 2, 4, 8 Gyr against the free-diffusion series and the J Fokker-Planck
//! (slow-diffusion) prediction; D_measured (per-star kick sums, at 8 Gyr; stderr and chi-squared
//! 68% interval) against the analytic D_II; and, per mass decade, D_measured and D_II, the
//! encounters a star expects from the decade in 8 Gyr, Fisher's G2 of the kick sums, and how many
//! escaped stars took their largest kick from that decade.
//! Times are wall-clock on the shared 2-core machine; about 1.5 s per star per scenario.

use erasure::galaxy::BarNormalisation;
use erasure::montecarlo::accumulate::FreeSeries;
use erasure::montecarlo::encounter::GaussianKicks;
use erasure::montecarlo::ensemble::{self, EnsembleSpec};
use erasure::montecarlo::prediction::{InitialAction, libration_escaped_fraction};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics};
use erasure::montecarlo::statistics::{Interval, Stat, stat_cell};
use erasure::report::run::{run_scenario, setup};
use erasure::resonance::Pendulum;
use erasure::units;
use statrs::distribution::{ChiSquared, ContinuousCDF};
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
            let free_series = FreeSeries {
                diffusion: d,
                half_width: 1.0,
            };
            let (acc, _) = ensemble::accumulate_range(
                &spec,
                &dynamics,
                &kicks,
                Some(free_series),
                0..spec.stars,
                None,
                false,
                &|| {},
            )?;
            let times = spec.output_times();
            let series = acc.time_series();
            let free_all = acc
                .predicted_escaped_free()
                .expect("a free series was given");
            let (lib, _) = libration_escaped_fraction(&pendulum, d, action, &times);
            for (k, p) in series.iter().enumerate() {
                let free = free_all[k];
                println!(
                    "| {delta} | {initial:?} | {:.3} | {:.4} +- {} | {:.4} | {:.4} |",
                    p.time / t_diff,
                    p.escaped.value,
                    err(p.escaped.stderr, 4),
                    lib[k],
                    free
                );
            }
        }
    }
    println!();
    Ok(())
}

/// "[lo, hi]" of a fraction (`factor` 1) or, times `factor`, of a D (4 significant digits);
/// "-" if undefined.
/// A standard error to `digits` decimals, or "n/a (REASON)".
fn err(e: Stat, digits: usize) -> String {
    stat_cell(e, |e| format!("{e:.digits$}"))
}

fn show(i: Stat<Interval>, factor: f64) -> String {
    stat_cell(i, |i| {
        if factor == 1.0 {
            format!("[{:.4}, {:.4}]", i.lo, i.hi)
        } else {
            format!("[{:.3e}, {:.3e}]", i.lo * factor, i.hi * factor)
        }
    })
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
            let summary = run_scenario(&s, None, false, &|| {})?.summary;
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
                "| t [Gyr] | escaped (MC) | escaped 68% CP | free-diffusion series | J Fokker-Planck | untrapped (MC) |"
            );
            println!("|---|---|---|---|---|---|");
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
                    "| {t:.0} | {:.4} +- {} | {} | {:.4} | {lib} | {:.4} +- {} |",
                    p.escaped.value,
                    err(p.escaped.stderr, 4),
                    show(Ok(p.escaped_ci68), 1.0),
                    summary.predicted_escaped_free[k],
                    p.untrapped.value,
                    err(p.untrapped.stderr, 4)
                );
            }
            let last = summary.series.last().unwrap();
            println!(
                "\nD_measured(8 Gyr) = {:.4e} +- {} (68% chi-squared interval {}), D_II = {:.4e} (tidal would be {:.4e}) kpc^2 km^2 s^-2 / Gyr; single-kick share of escapes {}\n",
                per_gyr(last.diffusion.value),
                stat_cell(last.diffusion.stderr, |e| format!("{:.2e}", per_gyr(e))),
                show(last.diffusion_ci68, per_gyr(1.0)),
                per_gyr(summary.d_analytic),
                per_gyr(summary.d_analytic_tidal),
                stat_cell(summary.single_kick_escape_share, |s| format!(
                    "{:.3} +- {}",
                    s.value,
                    err(s.stderr, 3)
                ))
            );
            println!(
                "| M [M_sun] | D_measured +- stderr | 68% chi-squared interval | nu | P(chi2_nu <= nu D_measured / D_II) | D_II | encounters per star in 8 Gyr (expected) | G2 kurtosis | escaped stars whose largest kick is here |"
            );
            println!("|---|---|---|---|---|---|---|---|---|");
            for b in &summary.bins {
                // how far into its own sampling law D_measured lies if D_II is the truth: the
                // chi-squared tail below (near 0: D_measured is improbably low; near 1: high)
                let nu = b.d_measured_degrees_of_freedom.unwrap_or(f64::NAN);
                let d = b.d_measured.map_or(f64::NAN, |d| d.value);
                let tail = ChiSquared::new(nu).map_or(f64::NAN, |c| c.cdf(nu * d / b.d_analytic));
                println!(
                    "| {:.0e}..{:.0e} | {:.3e} +- {} | {} | {nu:.1} | {tail:.3} | {:.3e} | {:.3e} | {} | {} |",
                    b.mass_lo,
                    b.mass_hi,
                    per_gyr(d),
                    stat_cell(b.d_measured.and_then(|d| d.stderr), |e| format!(
                        "{:.2e}",
                        per_gyr(e)
                    )),
                    show(b.d_measured_ci68, per_gyr(1.0)),
                    per_gyr(b.d_analytic),
                    b.expected_encounters_per_star,
                    stat_cell(b.excess_kurtosis, |k| format!(
                        "{:.2} +- {}",
                        k.value,
                        err(k.stderr, 2)
                    )),
                    b.escaped_with_largest_kick_here
                );
            }
            println!();
        }
    }
    Ok(())
}
