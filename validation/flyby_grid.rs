//! Validation: the paper's flyby grid (`sec:comparison_results`, Table 2) for both encounter
//! geometries, with R^2 next to the paper's, and the diagnostics that explain the disagreements
//! (R^2 without the |w| = 0 column, without the b = 0 row, and for |w| >= 100 km/s).
//!
//! Run (about 2 minutes for both geometries on 2 cores with the analytic bar, ~8 with the
//! Ferrers bar):
//!     cargo run --release --example flyby_grid -- [SCENARIO] [--quick]
//! `--quick` uses 12 x 12 (b, |w|) points instead of 40 x 40. See validation/README_flyby.md.

// Table rows and delay columns are indexed together with the paper's table.
#![allow(clippy::needless_range_loop)]

use erasure::orbit::flyby::{Geometry, r2_score};
use erasure::orbit::grid::{GridAxes, GridPoint, linear_spaced, log_spaced, run_grid};
use erasure::report::flyby::{bar_description, flyby_setup};
use erasure::report::paper::{TABLE2_DELAYS_GYR, TABLE2_R2};
use erasure::units;
use std::path::PathBuf;
use std::time::Instant;

fn r2_where(points: &[&GridPoint], d: usize, keep: &dyn Fn(&GridPoint) -> bool) -> f64 {
    let (t, p): (Vec<f64>, Vec<f64>) = points
        .iter()
        .filter(|p| keep(p))
        .map(|p| (p.delta_lz_sim[d], p.delta_lz_impulse))
        .unzip();
    r2_score(&t, &p)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let path = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from);
    let s = erasure::scenario::load(path.as_deref())?;
    let setup = flyby_setup(&s)?;
    let bar = bar_description(&s);
    let f = &s.flyby;
    let n = if quick { 12 } else { 40 };
    let axes = GridAxes {
        masses: log_spaced(1e5, 1e10, 6),
        impact_parameters: linear_spaced(0.0, 10.0, n),
        speeds: linear_spaced(0.0, 500.0, n),
    };
    let delays: Vec<f64> = TABLE2_DELAYS_GYR
        .iter()
        .map(|&d| units::from_gyr(d))
        .collect();
    let orbit = setup.unperturbed(f.encounter_time, f.grid.slow_angles, &delays)?;
    let profile = s.population().profile;
    println!("Scenario {}; {bar}", s.source);
    println!(
        "Grid 6 x {n} x {n} (M 1e5..1e10 M_sun, b 0..10 kpc, |w| 0..500 km/s) x {} slow angles, tolerance {:.0e}; t_enc = {:.3} Gyr",
        orbit.encounter_times.len(),
        setup.tolerance,
        units::to_gyr(f.encounter_time)
    );
    for geometry in [Geometry::Vertical, Geometry::InPlane] {
        let started = Instant::now();
        let grid = run_grid(&setup, &orbit, &profile, &axes, geometry, &|| {})?;
        println!(
            "\n== {:?} encounters ({:.1} s) ==",
            geometry,
            started.elapsed().as_secs_f64()
        );
        println!(
            "R^2 per delay (Gyr): ours / paper Table 2; then ours without |w| = 0, without b = 0, with |w| >= 100 km/s"
        );
        let dl = TABLE2_DELAYS_GYR;
        print!("{:>10}", "M [M_sun]");
        for d in dl {
            print!(" | {:>15}", format!("dt={d}"));
        }
        println!();
        for i in 0..=6 {
            let pts: Vec<&GridPoint> = if i < 6 {
                grid.points
                    .iter()
                    .filter(|p| p.mass == axes.masses[i])
                    .collect()
            } else {
                grid.points.iter().collect()
            };
            let label = if i < 6 {
                format!("{:.0e}", axes.masses[i])
            } else {
                "all".into()
            };
            print!("{label:>10}");
            for d in 0..6 {
                let ours = if i < 6 {
                    grid.r2_per_mass[i][d]
                } else {
                    grid.r2_all[d]
                };
                print!(" | {:>7.2} / {:>5.2}", ours, TABLE2_R2[i][d]);
            }
            println!();
            print!("{:>10}", "");
            for d in 0..6 {
                print!(
                    " | {:>4.2},{:>4.2},{:>4.2}",
                    r2_where(&pts, d, &|p| p.speed > 0.0),
                    r2_where(&pts, d, &|p| p.impact_parameter > 0.0),
                    r2_where(&pts, d, &|p| p.speed >= 100.0)
                );
            }
            println!();
        }
    }
    Ok(())
}
