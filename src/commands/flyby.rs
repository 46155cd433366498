//! `erasure flyby`, `flyby-grid`, `flyby-map`, `ferrers-fit`. Owned by the flyby work (H4).
//!
//! Each loads the scenario, builds the Galaxy of `[bar]` (analytic or Ferrers) and the star of
//! DESIGN.md 2.6, calls `orbit`, and writes text, JSON or HDF5. Only here and in the writers are
//! internal units converted.

use crate::galaxy::BarNormalisation;
use crate::orbit::bar_fourier::{bar_resonance, circular_velocity};
use crate::orbit::ferrers_fit::{FerrersFitSpec, fit_ferrers};
use crate::orbit::flyby::{Encounter, FlybyOutcome, FlybySetup, Geometry, UnperturbedOrbit};
use crate::orbit::grid::{
    GridAxes, GridResult, MapAxes, linear_spaced, log_spaced, run_grid, run_map,
};
use crate::orbit::{AnalyticBar3d, Bar3d, FerrersBar, HostGalaxy};
use crate::output::flyby_hdf5::{self, Provenance};
use crate::output::table::Table;
use crate::resonance::{Resonance, ResonanceOrder};
use crate::scenario::{BarModel, ResonanceConfig, Scenario};
use crate::subhalo::ProfileKind;
use crate::units;
use anyhow::Context;
use serde_json::{Value, json};
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct FlybyArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, clap::Args)]
pub struct GridArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Write the grid to this HDF5 file (none unless given).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Override `[flyby] geometry` ("vertical" or "in_plane").
    #[arg(long)]
    pub geometry: Option<String>,
}

#[derive(Debug, clap::Args)]
pub struct MapArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Optional HDF5 output file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct FerrersFitArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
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

/// What every flyby output says about its approximations.
const APPROXIMATIONS: &str = "Galactic centre fixed; subhalo on a straight line at constant w; star of \
DESIGN.md 2.6 started at the flat-curve co-rotation radius with the halo's v_c; impulse prediction \
(x_star x Delta v)_z with the straight-line impulse at |u| and the rescaled b_vec; Delta I = Delta L_z / n_phi.";

/// The host Galaxy of `[bar]`, the resonance of that bar (epsilon, Delta I_half, tau_lib), and a
/// one-line description of the bar for outputs.
pub fn flyby_host(s: &Scenario) -> anyhow::Result<(HostGalaxy, Resonance, String)> {
    let host = s.host_galaxy()?;
    // The flyby star of DESIGN.md 2.6 is in co-rotation whatever `[resonance]` says.
    let mut corotation = s.clone();
    corotation.resonance = ResonanceConfig {
        n_r: ResonanceOrder::COROTATION.n_r,
        n_phi: ResonanceOrder::COROTATION.n_phi,
    };
    let res = corotation
        .resonance()
        .context("no co-rotation resonance in this barred Galaxy")?;
    let b = &s.bar;
    let description = match b.model {
        BarModel::Analytic => {
            let norm = match b.normalisation {
                BarNormalisation::Corotation => "corotation",
                BarNormalisation::AsPrinted => "as_printed",
            };
            let taper = b
                .vertical_taper
                .map_or("no vertical taper".to_string(), |z| {
                    format!("vertical taper z_b = {z} kpc")
                });
            format!(
                "analytic bar (A = {}, r_b = {} kpc, Omega_p = {} km/s/kpc, normalisation {norm}, {taper}); \
                 epsilon = |Phi_b(r_res)|",
                b.strength, b.scale_length, b.pattern_speed
            )
        }
        BarModel::Ferrers => format!(
            "Ferrers n = 2 bar (M = {:.4e} M_sun, a = {} kpc, b/a = {}, c/a = {:.4}, Omega_p = {} km/s/kpc); \
             epsilon = |m = 2 amplitude| at r_res of the full potential",
            b.ferrers_mass,
            b.ferrers_semi_major_axis,
            b.ferrers_axis_ratio_y,
            b.ferrers_axis_ratio_z,
            b.pattern_speed
        ),
    };
    Ok((host, res, description))
}

/// The star and host of the scenario's flyby (DESIGN.md 2.6).
pub fn flyby_setup(s: &Scenario) -> anyhow::Result<(FlybySetup, String)> {
    let (host, resonance, description) = flyby_host(s)?;
    let r = s.halo().v0 / s.bar.pattern_speed;
    let setup = FlybySetup {
        star_speed: host.halo.circular_velocity(r) + s.flyby.speed_offset,
        host,
        resonance,
        star_radius: r,
        duration: s.flyby.duration,
        tolerance: s.flyby.tolerance,
        frame: s.flyby.frame,
    };
    Ok((setup, description))
}

fn geometry_name(g: Geometry) -> &'static str {
    match g {
        Geometry::Vertical => "vertical",
        Geometry::InPlane => "in_plane",
    }
}

fn profile_name(k: ProfileKind) -> &'static str {
    match k {
        ProfileKind::Plummer => "plummer",
        ProfileKind::Hernquist => "hernquist",
    }
}

/// Check the encounters and their delays fit in the run.
fn check_span(setup: &FlybySetup, orbit: &UnperturbedOrbit) -> anyhow::Result<()> {
    let last = orbit.encounter_times.last().copied().unwrap_or(0.0)
        + orbit.delays.iter().cloned().fold(0.0, f64::max);
    if last > setup.duration {
        anyhow::bail!(
            "the last slow angle's encounter plus the largest delay ends at {:.3} Gyr, after the run's end \
             ({:.3} Gyr): lower flyby.encounter_time_gyr or flyby.slow_angles, or raise flyby.duration_gyr \
             (the slow angles span one libration period, {:.3} Gyr here)",
            units::to_gyr(last),
            units::to_gyr(setup.duration),
            units::to_gyr(
                orbit
                    .libration_period
                    .unwrap_or(setup.resonance.libration_period())
            )
        );
    }
    Ok(())
}

fn resonance_json(res: &Resonance) -> Value {
    json!({
        "resonance_radius_kpc": res.radius,
        "epsilon_km2_s2": res.epsilon,
        "half_width_kpc_km_s": res.half_width(),
        "libration_period_gyr": units::to_gyr(res.libration_period()),
    })
}

fn unperturbed_json(orbit: &UnperturbedOrbit) -> Value {
    json!({
        "libration_period_gyr": orbit.libration_period.map(units::to_gyr),
        "libration_amplitude_lz_kpc_km_s": orbit.libration_amplitude,
        "mean_lz_kpc_km_s": orbit.mean_lz,
        "jacobi_relative_error": orbit.jacobi_error,
    })
}

/// Index of the delay nearest the reference delay.
fn reference_index(delays: &[f64], reference: f64) -> usize {
    (0..delays.len())
        .min_by(|&a, &b| {
            (delays[a] - reference)
                .abs()
                .total_cmp(&(delays[b] - reference).abs())
        })
        .unwrap_or(0)
}

pub fn execute_flyby(args: FlybyArgs) -> anyhow::Result<()> {
    let s = crate::scenario::load(args.scenario.as_deref())?;
    let (setup, bar) = flyby_setup(&s)?;
    let f = &s.flyby;
    let profile = s.population().profile;
    let encounter = Encounter {
        kind: profile.kind,
        mass: f.subhalo_mass,
        scale_radius: profile.scale_radius(f.subhalo_mass),
        impact_parameter: f.impact_parameter,
        speed: f.subhalo_speed,
        geometry: f.geometry,
    };
    let orbit = setup.unperturbed(f.encounter_time, f.slow_angles, &f.delays)?;
    check_span(&setup, &orbit)?;
    let started = std::time::Instant::now();
    let outcomes: Vec<FlybyOutcome> = (0..orbit.encounter_times.len())
        .map(|k| setup.perturbed(&encounter, &orbit, k, setup.duration))
        .collect::<Result<_, _>>()?;
    let seconds_per_orbit = started.elapsed().as_secs_f64() / outcomes.len() as f64;
    let iref = reference_index(&f.delays, f.reference_delay);
    let n_phi = ResonanceOrder::COROTATION.n_phi as f64;
    let width = 2.0 * setup.resonance.half_width();
    let delays_gyr: Vec<f64> = f.delays.iter().map(|&d| units::to_gyr(d)).collect();
    let rows: Vec<Value> = outcomes
        .iter()
        .map(|o| {
            json!({
                "encounter_time_gyr": units::to_gyr(o.encounter_time),
                "slow_angle_at_encounter_rad": o.slow_angle,
                "relative_speed_km_s": o.relative_speed,
                "delta_lz_sim_kpc_km_s": o.delta_lz_sim,
                "delta_lz_impulse_kpc_km_s": o.delta_lz_impulse,
                "delta_i_over_width": o.delta_lz_sim[iref] / n_phi / width,
                "jacobi_before_km2_s2": o.jacobi_before,
                "jacobi_after_km2_s2": o.jacobi_after,
            })
        })
        .collect();
    let n = outcomes.len() as f64;
    let mean_sim: Vec<f64> = (0..f.delays.len())
        .map(|d| outcomes.iter().map(|o| o.delta_lz_sim[d]).sum::<f64>() / n)
        .collect();
    let mean_imp = outcomes.iter().map(|o| o.delta_lz_impulse).sum::<f64>() / n;
    if args.json {
        let out = json!({
            "command": "flyby",
            "scenario_source": s.source,
            "bar": bar,
            "resonance": resonance_json(&setup.resonance),
            "star": {"radius_kpc": setup.star_radius, "speed_km_s": setup.star_speed},
            "subhalo": {
                "profile": profile_name(encounter.kind),
                "subhalo_mass_msun": encounter.mass,
                "scale_radius_kpc": encounter.scale_radius,
                "impact_parameter_kpc": encounter.impact_parameter,
                "subhalo_speed_km_s": encounter.speed,
                "geometry": geometry_name(encounter.geometry),
            },
            "tolerance": setup.tolerance,
            "duration_gyr": units::to_gyr(setup.duration),
            "delays_gyr": delays_gyr,
            "reference_delay_gyr": delays_gyr[iref],
            "unperturbed": unperturbed_json(&orbit),
            "slow_angles": rows,
            "mean_over_slow_angles": {
                "delta_lz_sim_kpc_km_s": mean_sim,
                "delta_lz_impulse_kpc_km_s": mean_imp,
            },
            "seconds_per_perturbed_orbit": seconds_per_orbit,
            "approximations": APPROXIMATIONS,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!("Flyby ({}), {}", s.source, bar);
    println!(
        "Star: r = {:.4} kpc, v = {:.3} km/s; resonance: r_res = {:.4} kpc, epsilon = {:.3} (km/s)^2, \
         Delta I_half = {:.3} kpc km/s, tau_lib = {:.3} Gyr (pendulum)",
        setup.star_radius,
        setup.star_speed,
        setup.resonance.radius,
        setup.resonance.epsilon,
        setup.resonance.half_width(),
        units::to_gyr(setup.resonance.libration_period())
    );
    println!(
        "Unperturbed orbit: libration period {} , L_z amplitude {:.3} kpc km/s, relative Jacobi error {:.2e} over {:.2} Gyr",
        orbit
            .libration_period
            .map_or("not measurable (< 1 cycle)".into(), |p| format!(
                "{:.4} Gyr",
                units::to_gyr(p)
            )),
        orbit.libration_amplitude,
        orbit.jacobi_error,
        units::to_gyr(setup.duration)
    );
    println!(
        "Subhalo: {} M = {:.3e} M_sun, r_s = {:.4} kpc, b = {:.4} kpc, |w| = {:.2} km/s, {}; tolerance {:.1e}; {:.2} ms per perturbed orbit",
        profile_name(encounter.kind),
        encounter.mass,
        encounter.scale_radius,
        encounter.impact_parameter,
        encounter.speed,
        geometry_name(encounter.geometry),
        setup.tolerance,
        1e3 * seconds_per_orbit
    );
    let mut headers: Vec<String> = vec![
        "t_enc [Gyr]".into(),
        "slow angle [rad]".into(),
        "|u| [km/s]".into(),
    ];
    headers.extend(
        delays_gyr
            .iter()
            .map(|d| format!("dLz_sim(+{d} Gyr) [kpc km/s]")),
    );
    headers.extend([
        "dLz_impulse [kpc km/s]".into(),
        format!("dI/(2 dI_half) at +{} Gyr", delays_gyr[iref]),
        "E_J before [(km/s)^2]".into(),
        "E_J after [(km/s)^2]".into(),
    ]);
    let mut table = Table::new(&headers);
    for o in &outcomes {
        let mut row = vec![
            format!("{:.4}", units::to_gyr(o.encounter_time)),
            format!("{:.4}", o.slow_angle),
            format!("{:.2}", o.relative_speed),
        ];
        row.extend(o.delta_lz_sim.iter().map(|v| format!("{v:.4}")));
        row.extend([
            format!("{:.4}", o.delta_lz_impulse),
            format!("{:.4}", o.delta_lz_sim[iref] / n_phi / width),
            format!("{:.6}", o.jacobi_before),
            format!("{:.6}", o.jacobi_after),
        ]);
        table.push_row(row);
    }
    print!("{table}");
    println!("Approximations: {APPROXIMATIONS}");
    Ok(())
}

/// Table 2 of the paper: R^2 per mass (1e5..1e10) and for all masses, at the paper's delays.
pub const PAPER_TABLE2: [[f64; 6]; 7] = [
    [-3.45, 0.83, 0.94, 0.76, 0.67, -0.18],
    [-2.91, 0.79, 0.97, 0.79, 0.70, -0.13],
    [-1.80, 0.66, 0.97, 0.81, 0.70, -0.46],
    [-1.33, 0.26, 0.62, 0.66, 0.36, -3.86],
    [-4.17, -2.88, -3.12, 0.10, -1.21, -9.74],
    [-50.87, -24.50, -4.19, -2.52, -11.22, -26.84],
    [-0.08, 0.51, 0.71, 0.43, -1.59, -8.28],
];

fn progress_bar(len: u64) -> Option<indicatif::ProgressBar> {
    // Drawn on stderr (indicatif's default target), so tested on stderr (issue 7).
    std::io::stderr().is_terminal().then(|| {
        let pb = indicatif::ProgressBar::new(len);
        pb.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} flybys, eta {eta}")
                .expect("valid template"),
        );
        pb
    })
}

fn parse_geometry(name: &str) -> anyhow::Result<Geometry> {
    match name {
        "vertical" => Ok(Geometry::Vertical),
        "in_plane" => Ok(Geometry::InPlane),
        other => anyhow::bail!("--geometry {other:?}: allowed: \"vertical\" or \"in_plane\""),
    }
}

/// The paper's Table 2 beside ours, when the grid's masses are the paper's six decades and the
/// delays the paper's.
fn r2_text(grid: &GridResult, delays_gyr: &[f64]) -> String {
    let paper_layout = grid.axes.masses.len() == 6
        && grid
            .axes
            .masses
            .iter()
            .enumerate()
            .all(|(i, m)| (m.log10() - (5 + i) as f64).abs() < 1e-9)
        && delays_gyr.len() == 6
        && delays_gyr
            .iter()
            .zip(crate::scenario::flyby::PAPER_DELAYS_GYR)
            .all(|(a, b)| (a - b).abs() < 1e-12);
    let mut headers = vec!["M [M_sun]".to_string()];
    for d in delays_gyr {
        headers.push(format!("R2 dt={d} Gyr"));
        if paper_layout {
            headers.push("(paper)".into());
        }
    }
    let mut t = Table::new(&headers);
    let mut push = |label: String, ours: &[f64], paper: Option<&[f64; 6]>| {
        let mut row = vec![label];
        for (d, v) in ours.iter().enumerate() {
            row.push(format!("{v:.3}"));
            if let Some(p) = paper {
                row.push(format!("{:.2}", p[d]));
            }
        }
        t.push_row(row);
    };
    for (i, m) in grid.axes.masses.iter().enumerate() {
        push(
            format!("{m:.2e}"),
            &grid.r2_per_mass[i],
            paper_layout.then(|| &PAPER_TABLE2[i]),
        );
    }
    push(
        "all".into(),
        &grid.r2_all,
        paper_layout.then(|| &PAPER_TABLE2[6]),
    );
    t.to_string()
}

pub fn execute_grid(args: GridArgs) -> anyhow::Result<()> {
    let s = crate::scenario::load(args.scenario.as_deref())?;
    // Refuse a bad output path (or the scenario file itself) before the orbits, not after them.
    if let Some(path) = &args.out {
        let g = &s.flyby.grid;
        let points = (g.masses * g.impact_parameters * g.speeds) as u64;
        let values = points * (s.flyby.delays.len() as u64 * 3 + 3);
        let estimate = crate::output::h5file::estimated_size(values, 16, 8192);
        crate::output::h5file::check_output(path, estimate)?;
    }
    let (setup, bar) = flyby_setup(&s)?;
    let f = &s.flyby;
    let geometry = match &args.geometry {
        Some(g) => parse_geometry(g)?,
        None => f.geometry,
    };
    let g = &f.grid;
    let axes = GridAxes {
        masses: log_spaced(g.mass_min, g.mass_max, g.masses),
        impact_parameters: linear_spaced(0.0, g.impact_parameter_max, g.impact_parameters),
        speeds: linear_spaced(0.0, g.speed_max, g.speeds),
    };
    let orbit = setup.unperturbed(f.encounter_time, g.slow_angles, &f.delays)?;
    check_span(&setup, &orbit)?;
    let profile = s.population().profile;
    let n = axes.masses.len() * axes.impact_parameters.len() * axes.speeds.len();
    let pb = progress_bar(n as u64);
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let started = std::time::Instant::now();
    let grid = run_grid(&setup, &orbit, &profile, &axes, geometry, &tick)?;
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    let delays_gyr: Vec<f64> = f.delays.iter().map(|&d| units::to_gyr(d)).collect();
    let provenance = Provenance {
        seed: s.seed,
        scenario_toml: s.resolved_toml(),
        command: format!("erasure flyby-grid (geometry {})", geometry_name(geometry)),
        bar_description: bar.clone(),
        approximations: APPROXIMATIONS.into(),
    };
    // The results are printed before the file is written, so a failed write loses only it.
    let write = || match &args.out {
        Some(path) => flyby_hdf5::write_grid(path, &grid, &f.delays, &provenance),
        None => Ok(()),
    };
    let orbits = n * orbit.encounter_times.len();
    if args.json {
        let out = json!({
            "command": "flyby-grid",
            "scenario_source": s.source,
            "bar": bar,
            "geometry": geometry_name(geometry),
            "profile": profile_name(profile.kind),
            "masses_msun": axes.masses,
            "impact_parameters": axes.impact_parameters.len(),
            "impact_parameter_max_kpc": g.impact_parameter_max,
            "subhalo_speeds": axes.speeds.len(),
            "subhalo_speed_max_km_s": g.speed_max,
            "slow_angles": orbit.encounter_times.len(),
            "delays_gyr": delays_gyr,
            "r2_per_mass": grid.r2_per_mass,
            "r2_all_masses": grid.r2_all,
            "unperturbed": unperturbed_json(&orbit),
            "perturbed_orbits": orbits,
            "wall_seconds": elapsed,
            "out": args.out.as_ref().map(|p| p.display().to_string()),
            "approximations": APPROXIMATIONS,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        write()?;
        return Ok(());
    }
    println!(
        "Flyby grid ({}), {} encounters, {} profile; {}",
        s.source,
        geometry_name(geometry),
        profile_name(profile.kind),
        bar
    );
    println!(
        "{} x {} x {} points (M log-spaced {:.1e}..{:.1e} M_sun, b 0..{} kpc, |w| 0..{} km/s) x {} slow angles = {} orbits in {:.1} s",
        axes.masses.len(),
        axes.impact_parameters.len(),
        axes.speeds.len(),
        g.mass_min,
        g.mass_max,
        g.impact_parameter_max,
        g.speed_max,
        orbit.encounter_times.len(),
        orbits,
        elapsed
    );
    println!("R^2 = r2_score(Delta L_z^sim, Delta L_z^impulse), slow-angle means:");
    print!("{}", r2_text(&grid, &delays_gyr));
    println!("Approximations: {APPROXIMATIONS}");
    write()?;
    if let Some(path) = &args.out {
        println!("Wrote {}", path.display());
    }
    Ok(())
}

pub fn execute_map(args: MapArgs) -> anyhow::Result<()> {
    // Refuse a bad output path before the orbits, not after them.
    if let Some(path) = &args.out {
        crate::output::h5file::check_writable(path)?;
    }
    let s = crate::scenario::load(args.scenario.as_deref())?;
    let (setup, bar) = flyby_setup(&s)?;
    let f = &s.flyby;
    let m = &f.map;
    let masses = log_spaced(m.mass_min, m.mass_max, m.masses);
    let radii = log_spaced(m.scale_radius_min, m.scale_radius_max, m.scale_radii);
    let orbit = setup.unperturbed(f.encounter_time, f.grid.slow_angles, &[f.reference_delay])?;
    check_span(&setup, &orbit)?;
    let profile = s.population().profile;
    let pb = progress_bar((masses.len() * radii.len()) as u64);
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let map_axes = MapAxes {
        kind: profile.kind,
        masses: masses.clone(),
        scale_radii: radii.clone(),
        b_over_rs: m.impact_parameter_over_scale_radius,
        speed: f.subhalo_speed,
        geometry: f.geometry,
    };
    let points = run_map(&setup, &orbit, &map_axes, &tick)?;
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    let width = 2.0 * setup.resonance.half_width();
    let n_phi = ResonanceOrder::COROTATION.n_phi as f64;
    let ratio: Vec<f64> = points
        .iter()
        .map(|p| p.delta_lz_sim[0].abs() / n_phi / width)
        .collect();
    let cdm: Vec<f64> = masses.iter().map(|&mm| profile.scale_radius(mm)).collect();
    if let Some(path) = &args.out {
        let provenance = Provenance {
            seed: s.seed,
            scenario_toml: s.resolved_toml(),
            command: "erasure flyby-map".into(),
            bar_description: bar.clone(),
            approximations: APPROXIMATIONS.into(),
        };
        flyby_hdf5::write_map(
            path,
            &masses,
            &radii,
            &points,
            &ratio,
            f.geometry,
            &provenance,
        )?;
    }
    let nr = radii.len();
    if args.json {
        let rows: Vec<Vec<f64>> = ratio.chunks(nr).map(|c| c.to_vec()).collect();
        let half_rows: Vec<Vec<f64>> = ratio
            .chunks(nr)
            .map(|c| c.iter().map(|v| 2.0 * v).collect())
            .collect();
        let out = json!({
            "command": "flyby-map",
            "scenario_source": s.source,
            "bar": bar,
            "geometry": geometry_name(f.geometry),
            "profile": profile_name(profile.kind),
            "subhalo_speed_km_s": f.subhalo_speed,
            "impact_parameter_over_scale_radius": m.impact_parameter_over_scale_radius,
            "reference_delay_gyr": units::to_gyr(f.reference_delay),
            "half_width_kpc_km_s": setup.resonance.half_width(),
            "masses_msun": masses,
            "scale_radii_kpc": radii,
            "scenario_scale_radius_kpc": cdm,
            "delta_i_over_width": rows,
            "delta_i_over_half_width": half_rows,
            "approximations": APPROXIMATIONS,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "Flyby map ({}): |Delta I| / (2 Delta I_half) at t_enc + {} Gyr, b = {} r_s, |w| = {} km/s, {}; {}",
        s.source,
        units::to_gyr(f.reference_delay),
        m.impact_parameter_over_scale_radius,
        f.subhalo_speed,
        geometry_name(f.geometry),
        bar
    );
    println!(
        "2 Delta I_half = {:.3} kpc km/s. '*' marks values >= 1 (one kick can unbind); the last column is the scenario's r_s(M).",
        width
    );
    let mut headers = vec!["M [M_sun] \\ r_s [kpc]".to_string()];
    headers.extend(radii.iter().map(|r| format!("{r:.3}")));
    headers.push("r_s(M) [kpc]".into());
    let mut t = Table::new(&headers);
    for (i, mm) in masses.iter().enumerate() {
        let mut row = vec![format!("{mm:.2e}")];
        row.extend(ratio[i * nr..(i + 1) * nr].iter().map(|v| {
            if *v >= 1.0 {
                format!("{v:.2}*")
            } else {
                format!("{v:.3}")
            }
        }));
        row.push(format!("{:.3}", cdm[i]));
        t.push_row(row);
    }
    print!("{t}");
    Ok(())
}

pub fn execute_ferrers_fit(args: FerrersFitArgs) -> anyhow::Result<()> {
    let s = crate::scenario::load(args.scenario.as_deref())?;
    let halo = s.halo();
    let analytic = s.bar();
    let b = &s.bar;
    let start = FerrersBar::new(
        b.ferrers_mass,
        b.ferrers_semi_major_axis,
        b.ferrers_axis_ratio_y,
        b.ferrers_axis_ratio_z,
        b.pattern_speed,
    )?;
    let r_cr = analytic.corotation_radius;
    let spec = FerrersFitSpec {
        r_min: args.r_min_kpc.unwrap_or(analytic.scale_length),
        r_max: args.r_max_over_corotation * r_cr,
        radii: 96,
        fit_axis_ratios: args.fit_axis_ratios,
    };
    let fit = fit_ferrers(&AnalyticBar3d::new(analytic, None), &start, &spec);
    let bars: Vec<(&str, HostGalaxy)> = vec![
        (
            "analytic (scenario)",
            HostGalaxy {
                halo,
                bar: Bar3d::Analytic(AnalyticBar3d::new(analytic, None)),
            },
        ),
        (
            "Ferrers (scenario)",
            HostGalaxy {
                halo,
                bar: Bar3d::Ferrers(start.clone()),
            },
        ),
        (
            "Ferrers (fitted)",
            HostGalaxy {
                halo,
                bar: Bar3d::Ferrers(fit.bar.clone()),
            },
        ),
    ];
    let mut comparison = Vec::new();
    for (name, host) in &bars {
        let res = bar_resonance(host, ResonanceOrder::COROTATION);
        comparison.push((*name, res, res.map(|r| circular_velocity(host, r.radius))));
    }
    let [a1, a2, a3] = fit.bar.semi_axes;
    let norm = match analytic.normalisation {
        BarNormalisation::Corotation => "corotation",
        BarNormalisation::AsPrinted => "as_printed",
    };
    if args.json {
        let out = json!({
            "command": "ferrers-fit",
            "scenario_source": s.source,
            "analytic_normalisation": norm,
            "fitted": {
                "ferrers_mass_msun": fit.bar.mass,
                "ferrers_semi_major_axis_kpc": a1,
                "ferrers_axis_ratio_y": a2 / a1,
                "ferrers_axis_ratio_z": a3 / a1,
                "axis_ratios_fitted": args.fit_axis_ratios,
            },
            "relative_rms_residual": fit.relative_rms_residual,
            "radii_kpc": fit.radii,
            "analytic_force_km2_s2_per_kpc": fit.analytic_force,
            "ferrers_force_km2_s2_per_kpc": fit.ferrers_force,
            "bars": comparison.iter().map(|(name, res, vc)| json!({
                "bar": name,
                "resonance": res.as_ref().map(resonance_json),
                "circular_velocity_at_resonance_km_s": vc,
            })).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "Ferrers n = 2 fit to the analytic bar ({norm} normalisation) along the major axis, R in [{:.3}, {:.3}] kpc ({} radii), {} Nelder-Mead iterations",
        spec.r_min, spec.r_max, spec.radii, fit.iterations
    );
    println!(
        "Fitted: ferrers_mass_msun = {:.5e} (log10 = {:.4}), ferrers_semi_major_axis_kpc = {:.4}, ferrers_axis_ratio_y = {:.4}, ferrers_axis_ratio_z = {:.4}{}",
        fit.bar.mass,
        fit.bar.mass.log10(),
        a1,
        a2 / a1,
        a3 / a1,
        if args.fit_axis_ratios {
            ""
        } else {
            " (axis ratios held at the scenario's)"
        }
    );
    println!(
        "Residual: rms(F_Ferrers - F_analytic) / rms(F_analytic) = {:.4}",
        fit.relative_rms_residual
    );
    let mut t = Table::new(&[
        "R [kpc]",
        "F_analytic [(km/s)^2/kpc]",
        "F_Ferrers [(km/s)^2/kpc]",
        "residual [(km/s)^2/kpc]",
    ]);
    for k in (0..fit.radii.len()).step_by(8) {
        t.push_row([
            format!("{:.3}", fit.radii[k]),
            format!("{:.3}", fit.analytic_force[k]),
            format!("{:.3}", fit.ferrers_force[k]),
            format!("{:.3}", fit.ferrers_force[k] - fit.analytic_force[k]),
        ]);
    }
    print!("{t}");
    println!(
        "The bars side by side (co-rotation; r_res from the full potential, epsilon = |m = 2 amplitude| there):"
    );
    let mut t = Table::new(&[
        "bar",
        "r_res [kpc]",
        "v_c(r_res) [km/s]",
        "epsilon [(km/s)^2]",
        "Delta I_half [kpc km/s]",
        "tau_lib [Gyr]",
    ]);
    for (name, res, vc) in &comparison {
        match res {
            Some(r) => t.push_row([
                name.to_string(),
                format!("{:.4}", r.radius),
                format!("{:.3}", vc.unwrap_or(f64::NAN)),
                format!("{:.3}", r.epsilon),
                format!("{:.3}", r.half_width()),
                format!("{:.3}", units::to_gyr(r.libration_period())),
            ]),
            None => t.push_row([
                name.to_string(),
                "none".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ]),
        }
    }
    print!("{t}");
    Ok(())
}
