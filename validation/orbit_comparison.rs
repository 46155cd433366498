//! The three-way comparison (`report::orbit_comparison`): the orbit ensemble, the impulse
//! pendulum and the calibrated pendulum on one population, written as a markdown table and a
//! figure into validation/out/ (validation/README_orbits.md).
//!
//! `cargo run --release --locked --example orbit_comparison -- [ORBIT_STARS] [PENDULUM_STARS]
//! [THREADS] [KEY=VALUE ...]` on scenarios/orbit_comparison.toml (run from the repository root;
//! default 200, 2000, 2), e.g. `subhaloes.kick=tidal` for the Galactic-centre frame (the name of
//! the outputs carries the frame). Refuses to replace an existing output.
use erasure::output::plot::{Axis, Chart, Figure, Series};
use erasure::report::orbit_comparison::{Column, Comparison, compare};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

fn interval(c: &Column) -> String {
    format!(
        "{:.3} [{:.3}, {:.3}]",
        c.escaped, c.escaped_ci68[0], c.escaped_ci68[1]
    )
}

fn d(c: &Column) -> String {
    format!("{:.0} +- {:.0}", c.d, c.d_stderr)
}

fn table(c: &Comparison, command: &str, seconds: f64) -> String {
    let mut s = String::new();
    let r = &c.orbit_report;
    let _ = writeln!(
        s,
        "Frame {}, density_scale {}, M >= {:e} M_sun, b <= {} kpc, seed {}; {} orbit stars, {} \
         pendulum stars each; analytic impulse D_II of the cut population {:.0} (kpc km/s)^2/Gyr. \
         Orbits: {:.0} encounters per star, aim mismatch rms {:.3} b ({:.3} kpc). Escaped \
         fractions with Clopper-Pearson 68% intervals; D = <X^2>/(2t) in (kpc km/s)^2/Gyr +- its \
         standard error; z = difference / combined standard error (orbits minus pendulum).\n",
        c.frame,
        c.density_scale,
        c.mass_min_msun,
        c.impact_parameter_max_kpc,
        c.seed,
        c.orbit_stars,
        c.pendulum_stars,
        c.d_analytic,
        r.encounters_per_star,
        r.aim_mismatch_rms,
        r.aim_mismatch_rms_kpc
    );
    let _ = writeln!(s, "Command: `{command}` ({seconds:.0} s wall).\n");
    let _ = writeln!(
        s,
        "| t (Gyr) | escaped, orbits | escaped, impulse | escaped, calibrated | D orbits | D impulse | \
         D calibrated | z(D) vs impulse | z(D) vs calibrated | z(esc) vs impulse | z(esc) vs calibrated |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &c.rows {
        let _ = writeln!(
            s,
            "| {:.2} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} |",
            row.time_gyr,
            interval(&row.orbits),
            interval(&row.impulse),
            interval(&row.calibrated),
            d(&row.orbits),
            d(&row.impulse),
            d(&row.calibrated),
            row.z_d_impulse,
            row.z_d_calibrated,
            row.z_escaped_impulse,
            row.z_escaped_calibrated
        );
    }
    s
}

fn figure(c: &Comparison, name: &str) -> Figure {
    let names = ["orbits", "pendulum, impulse", "pendulum, calibrated"];
    let columns = |k: usize| -> Vec<(f64, Column)> {
        c.rows
            .iter()
            .map(|r| (r.time_gyr, [r.orbits, r.impulse, r.calibrated][k]))
            .collect()
    };
    let mut escaped = Chart::new(
        "escaped fraction (68% intervals)",
        Axis::linear("t (Gyr)"),
        Axis::linear("escaped fraction").with_range(0.0, 1.0),
    );
    let mut diffusion = Chart::new(
        "D = <X^2>/(2t) (+- 1 standard error)",
        Axis::linear("t (Gyr)"),
        Axis::log("D ((kpc km/s)^2 / Gyr)"),
    );
    for (k, label) in names.iter().enumerate() {
        let cols = columns(k);
        escaped = escaped.with(
            Series::line(
                label,
                k,
                cols.iter().map(|(t, c)| (*t, c.escaped)).collect(),
            )
            .with_band(
                cols.iter()
                    .map(|(t, c)| (*t, c.escaped_ci68[0], c.escaped_ci68[1]))
                    .collect(),
            ),
        );
        let finite: Vec<_> = cols.iter().filter(|(_, c)| c.d > 0.0).collect();
        diffusion = diffusion.with(
            Series::line(label, k, finite.iter().map(|(t, c)| (*t, c.d)).collect()).with_band(
                finite
                    .iter()
                    .map(|(t, c)| {
                        let e = if c.d_stderr.is_finite() {
                            c.d_stderr
                        } else {
                            0.0
                        };
                        (*t, (c.d - e).max(0.5 * c.d), c.d + e)
                    })
                    .collect(),
            ),
        );
    }
    diffusion = diffusion.with_horizontal(c.d_analytic, "analytic impulse D_II");
    Figure {
        name: name.into(),
        note: format!(
            "{} frame, density_scale {}, M >= {:e} M_sun, b <= {} kpc: {} orbit stars, {} pendulum stars",
            c.frame,
            c.density_scale,
            c.mass_min_msun,
            c.impact_parameter_max_kpc,
            c.orbit_stars,
            c.pendulum_stars
        ),
        columns: 2,
        row_height: erasure::output::plot::ROW_HEIGHT,
        panels: vec![escaped, diffusion],
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let number = |i: usize, default: u64| -> anyhow::Result<u64> {
        Ok(match args.get(i) {
            Some(a) => a.parse()?,
            None => default,
        })
    };
    let (orbit_stars, pendulum_stars, threads) = (number(1, 200)?, number(2, 2000)?, number(3, 2)?);
    let mut overrides: Vec<erasure::scenario::Override> = args
        .iter()
        .skip(4)
        .map(|a| erasure::scenario::parse_assignment(a).map_err(anyhow::Error::msg))
        .collect::<Result<_, _>>()?;
    overrides.push((
        "orbits.stars".into(),
        toml::Value::Integer(orbit_stars as i64),
    ));
    overrides.push((
        "ensemble.stars".into(),
        toml::Value::Integer(pendulum_stars as i64),
    ));
    let scenario = erasure::scenario::load(Some(Path::new("scenarios/orbit_comparison.toml")))?
        .with_overrides(&overrides)?;
    let frame = match scenario.subhaloes.kick {
        erasure::subhalo::KickFrame::FixedCentre => "fixed_centre",
        erasure::subhalo::KickFrame::GalacticCentre => "galactic_centre",
    };
    let name = format!("orbit_comparison_{frame}");
    let dir = Path::new("validation/out");
    std::fs::create_dir_all(dir)?;
    let md = dir.join(format!("{name}.md"));
    for p in [md.clone(), dir.join(format!("{name}.png"))] {
        anyhow::ensure!(!p.exists(), "{} exists: move it away first", p.display());
    }
    let start = Instant::now();
    let comparison = compare(&scenario, Some(threads as usize), &|| {})?;
    let seconds = start.elapsed().as_secs_f64();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let text = table(&comparison, &command, seconds);
    print!("{text}");
    std::fs::write(&md, &text)?;
    std::fs::write(
        dir.join(format!("{name}.json")),
        serde_json::to_string_pretty(&comparison)?,
    )?;
    erasure::output::plot::write(&figure(&comparison, &name), dir)?;
    println!("written: {}, .json, .png, .svg", md.display());
    Ok(())
}
