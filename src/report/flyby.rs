//! The flyby reports: [`flyby`] (one encounter over the slow angles), [`flyby_grid`] (the
//! paper's (M, b, |w|) grid and its R^2, Table `tab:r2_scores`), [`flyby_map`] (Delta I over
//! (M, r_s) at fixed b/r_s and |w|). Each builds the Galaxy of `[bar]` (analytic or Ferrers)
//! and the star of docs/design.md 2.6, calls `orbit`, and returns a serialisable report in external
//! units (the commands' `--json` objects; text and HDF5 are views of the same structs).
//!
//! Reproducibility: every number is a deterministic function of the scenario except the
//! wall-clock timings, `seconds_per_perturbed_orbit` (flyby) and `wall_seconds` (flyby-grid).

use super::ReportError;
use crate::galaxy::BarNormalisation;
use crate::orbit::HostGalaxy;
use crate::orbit::IntegrationError;
use crate::orbit::failure::{EncounterFailure, integration_failure_in_gyr};
use crate::orbit::flyby::{Encounter, FlybyOutcome, FlybySetup, Geometry, UnperturbedOrbit};
use crate::orbit::grid::{
    GridAxes, GridPoint, MapAxes, linear_spaced, log_spaced, run_grid, run_map,
};
use crate::resonance::{Resonance, ResonanceOrder};
use crate::scenario::{BarModel, ResonanceConfig, Scenario};
use crate::subhalo::ProfileKind;
use crate::units;
use serde::Serialize;

/// What every flyby output says about its approximations.
pub const APPROXIMATIONS: &str = "Galactic centre fixed; subhalo on a straight line at constant w; star of \
docs/design.md 2.6 started at the flat-curve co-rotation radius with the halo's v_c; impulse prediction \
(x_star x Delta v)_z with the straight-line impulse at |u| and the rescaled b_vec; Delta I = Delta L_z / n_phi.";

/// The `[flyby] geometry` value as written in a scenario file.
pub fn geometry_name(g: Geometry) -> &'static str {
    match g {
        Geometry::Vertical => "vertical",
        Geometry::InPlane => "in_plane",
    }
}

/// The `[subhaloes] profile` value as written in a scenario file.
pub fn profile_name(k: ProfileKind) -> &'static str {
    match k {
        ProfileKind::Plummer => "plummer",
        ProfileKind::Hernquist => "hernquist",
    }
}

/// The scenario with `[resonance]` set to co-rotation: the flyby star of docs/design.md 2.6 is in
/// co-rotation whatever `[resonance]` says.
pub fn corotation(s: &Scenario) -> Scenario {
    let mut corotation = s.clone();
    corotation.resonance = ResonanceConfig {
        n_r: ResonanceOrder::COROTATION.n_r,
        n_phi: ResonanceOrder::COROTATION.n_phi,
    };
    corotation
}

/// The bar of `[bar] model` in one line, for outputs.
pub fn bar_description(s: &Scenario) -> String {
    let b = &s.bar;
    match b.model {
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
    }
}

/// The host Galaxy of `[bar]` and the co-rotation resonance of that bar (epsilon, Delta I_half,
/// tau_lib).
pub fn flyby_host(s: &Scenario) -> Result<(HostGalaxy, Resonance), ReportError> {
    let host = s.host_galaxy()?;
    let res = corotation(s).resonance()?;
    Ok((host, res))
}

/// The star and host of the scenario's flyby (docs/design.md 2.6).
pub fn flyby_setup(s: &Scenario) -> Result<FlybySetup, ReportError> {
    let (host, resonance) = flyby_host(s)?;
    let r = s.halo().v0 / s.bar.pattern_speed;
    Ok(FlybySetup {
        star_speed: host.halo.circular_velocity(r) + s.flyby.speed_offset,
        host,
        resonance,
        star_radius: r,
        duration: s.flyby.duration,
        tolerance: s.flyby.tolerance,
        frame: s.flyby.frame,
    })
}

/// `failure` with the scenario keys that would let its orbit be integrated: `geometry` names
/// the keys that make the command's subhaloes pass farther or less concentrated (a close,
/// compact subhalo's force is steep and its pulse short), then the tolerance.
fn encounter_error(s: &Scenario, failure: EncounterFailure, geometry: &str) -> ReportError {
    ReportError::Encounter {
        failure: Box::new(failure),
        help: format!(
            "the subhalo passes too close or is too compact for the integrator: try {geometry}, \
             or a looser flyby.tolerance (now {:e})",
            s.flyby.tolerance
        ),
    }
}

/// `error`, met integrating the star without a subhalo (its libration and its states at the
/// encounters), with the keys that set that orbit's integration.
fn unperturbed_error(s: &Scenario, error: IntegrationError) -> ReportError {
    ReportError::Invalid(format!(
        "the star's unperturbed orbit (no subhalo) could not be integrated: {}; try a looser \
         flyby.tolerance (now {:e}) or a shorter flyby.duration_gyr",
        integration_failure_in_gyr(&error),
        s.flyby.tolerance
    ))
}

/// Check the encounters and their delays fit in the run.
fn check_span(setup: &FlybySetup, orbit: &UnperturbedOrbit) -> Result<(), ReportError> {
    let last = orbit.encounter_times.last().copied().unwrap_or(0.0)
        + orbit.delays.iter().cloned().fold(0.0, f64::max);
    if last > setup.duration {
        return Err(ReportError::FlybySpan(format!(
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
        )));
    }
    Ok(())
}

/// Index of the reference delay among the delays. The scenario refuses a reference delay that
/// is not one of its delays (`scenario::flyby`), so this fails only for a configuration built
/// by hand; it never falls back to the nearest delay, which would report Delta I at a delay
/// nobody asked for.
fn reference_index(delays: &[f64], reference: f64) -> Result<usize, ReportError> {
    delays.iter().position(|&d| d == reference).ok_or_else(|| {
        ReportError::Invalid(format!(
            "flyby.reference_delay_gyr = {} is not one of flyby.delays_gyr = {:?} Gyr",
            units::to_gyr(reference),
            delays.iter().map(|&d| units::to_gyr(d)).collect::<Vec<_>>()
        ))
    })
}

/// The flyby star's co-rotation resonance.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlybyResonance {
    pub resonance_radius_kpc: f64,
    pub epsilon_km2_s2: f64,
    pub half_width_kpc_km_s: f64,
    pub libration_period_gyr: f64,
}

impl FlybyResonance {
    fn of(res: &Resonance) -> Self {
        Self {
            resonance_radius_kpc: res.radius,
            epsilon_km2_s2: res.epsilon,
            half_width_kpc_km_s: res.half_width(),
            libration_period_gyr: units::to_gyr(res.libration_period()),
        }
    }
}

/// The unperturbed orbit's libration, measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Unperturbed {
    /// None (null) if the run holds fewer than two cycles.
    pub libration_period_gyr: Option<f64>,
    pub libration_amplitude_lz_kpc_km_s: f64,
    pub mean_lz_kpc_km_s: f64,
    pub jacobi_relative_error: f64,
}

impl Unperturbed {
    fn of(orbit: &UnperturbedOrbit) -> Self {
        Self {
            libration_period_gyr: orbit.libration_period.map(units::to_gyr),
            libration_amplitude_lz_kpc_km_s: orbit.libration_amplitude,
            mean_lz_kpc_km_s: orbit.mean_lz,
            jacobi_relative_error: orbit.jacobi_error,
        }
    }
}

/// The star of docs/design.md 2.6.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Star {
    pub radius_kpc: f64,
    pub speed_km_s: f64,
}

/// The flyby's subhalo.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Subhalo {
    pub profile: &'static str,
    pub subhalo_mass_msun: f64,
    pub scale_radius_kpc: f64,
    pub impact_parameter_kpc: f64,
    pub subhalo_speed_km_s: f64,
    pub geometry: &'static str,
}

/// One slow angle's encounter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlowAngleRow {
    pub encounter_time_gyr: f64,
    pub slow_angle_at_encounter_rad: f64,
    pub relative_speed_km_s: f64,
    /// One per delay of `delays_gyr`.
    pub delta_lz_sim_kpc_km_s: Vec<f64>,
    pub delta_lz_impulse_kpc_km_s: f64,
    /// Delta I / (2 Delta I_half) at the reference delay.
    pub delta_i_over_width: f64,
    pub jacobi_before_km2_s2: f64,
    pub jacobi_after_km2_s2: f64,
}

/// Means over the slow angles.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlowAngleMeans {
    pub delta_lz_sim_kpc_km_s: Vec<f64>,
    pub delta_lz_impulse_kpc_km_s: f64,
}

/// `erasure flyby`'s result, external units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlybyReport {
    pub command: &'static str,
    pub scenario_source: String,
    /// The bar in words.
    pub bar: String,
    pub resonance: FlybyResonance,
    pub star: Star,
    pub subhalo: Subhalo,
    /// DOP853 relative tolerance.
    pub tolerance: f64,
    pub duration_gyr: f64,
    pub delays_gyr: Vec<f64>,
    pub reference_delay_gyr: f64,
    pub unperturbed: Unperturbed,
    pub slow_angles: Vec<SlowAngleRow>,
    pub mean_over_slow_angles: SlowAngleMeans,
    /// Wall-clock time per perturbed orbit, s (the one number that is not reproducible).
    pub seconds_per_perturbed_orbit: f64,
    pub approximations: &'static str,
}

/// One flyby of `[flyby]` over its slow angles (docs/design.md 2.6).
pub fn flyby(s: &Scenario) -> Result<FlybyReport, ReportError> {
    let setup = flyby_setup(s)?;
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
    let orbit = setup
        .unperturbed(f.encounter_time, f.slow_angles, &f.delays)
        .map_err(|e| unperturbed_error(s, e))?;
    check_span(&setup, &orbit)?;
    let started = std::time::Instant::now();
    let outcomes: Vec<FlybyOutcome> = (0..orbit.encounter_times.len())
        .map(|k| {
            setup
                .perturbed(&encounter, &orbit, k, setup.duration)
                .map_err(|e| {
                    let failure = setup.encounter_failure(&encounter, &orbit, k, e);
                    encounter_error(
                        s,
                        failure,
                        "a larger flyby.impact_parameter_kpc or subhaloes.scale_radius_factor, \
                         a smaller flyby.subhalo_mass_msun",
                    )
                })
        })
        .collect::<Result<_, _>>()?;
    let seconds_per_orbit = started.elapsed().as_secs_f64() / outcomes.len() as f64;
    let iref = reference_index(&f.delays, f.reference_delay)?;
    let n_phi = ResonanceOrder::COROTATION.n_phi as f64;
    let width = 2.0 * setup.resonance.half_width();
    let delays_gyr: Vec<f64> = f.delays.iter().map(|&d| units::to_gyr(d)).collect();
    let n = outcomes.len() as f64;
    let mean_sim: Vec<f64> = (0..f.delays.len())
        .map(|d| outcomes.iter().map(|o| o.delta_lz_sim[d]).sum::<f64>() / n)
        .collect();
    let mean_imp = outcomes.iter().map(|o| o.delta_lz_impulse).sum::<f64>() / n;
    Ok(FlybyReport {
        command: "flyby",
        scenario_source: s.source.clone(),
        bar: bar_description(s),
        resonance: FlybyResonance::of(&setup.resonance),
        star: Star {
            radius_kpc: setup.star_radius,
            speed_km_s: setup.star_speed,
        },
        subhalo: Subhalo {
            profile: profile_name(encounter.kind),
            subhalo_mass_msun: encounter.mass,
            scale_radius_kpc: encounter.scale_radius,
            impact_parameter_kpc: encounter.impact_parameter,
            subhalo_speed_km_s: encounter.speed,
            geometry: geometry_name(encounter.geometry),
        },
        tolerance: setup.tolerance,
        duration_gyr: units::to_gyr(setup.duration),
        reference_delay_gyr: delays_gyr[iref],
        delays_gyr,
        unperturbed: Unperturbed::of(&orbit),
        slow_angles: outcomes
            .iter()
            .map(|o| SlowAngleRow {
                encounter_time_gyr: units::to_gyr(o.encounter_time),
                slow_angle_at_encounter_rad: o.slow_angle,
                relative_speed_km_s: o.relative_speed,
                delta_lz_sim_kpc_km_s: o.delta_lz_sim.clone(),
                delta_lz_impulse_kpc_km_s: o.delta_lz_impulse,
                delta_i_over_width: o.delta_lz_sim[iref] / n_phi / width,
                jacobi_before_km2_s2: o.jacobi_before,
                jacobi_after_km2_s2: o.jacobi_after,
            })
            .collect(),
        mean_over_slow_angles: SlowAngleMeans {
            delta_lz_sim_kpc_km_s: mean_sim,
            delta_lz_impulse_kpc_km_s: mean_imp,
        },
        seconds_per_perturbed_orbit: seconds_per_orbit,
        approximations: APPROXIMATIONS,
    })
}

/// `erasure flyby-grid`'s result, external units. `points` (every grid point, mean over the
/// slow angles; M_sun, kpc, km/s, kpc km/s) is for the HDF5 file and not in the JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlybyGridReport {
    pub command: &'static str,
    pub scenario_source: String,
    pub bar: String,
    pub geometry: &'static str,
    pub profile: &'static str,
    pub masses_msun: Vec<f64>,
    /// How many impact parameters, linearly spaced over [0, impact_parameter_max_kpc].
    pub impact_parameters: usize,
    pub impact_parameter_max_kpc: f64,
    /// How many |w|, linearly spaced over [0, subhalo_speed_max_km_s].
    pub subhalo_speeds: usize,
    pub subhalo_speed_max_km_s: f64,
    /// How many slow angles each point averages over.
    pub slow_angles: usize,
    pub delays_gyr: Vec<f64>,
    /// `r2[mass][delay]` = r2_score(Delta L_z^sim, Delta L_z^impulse).
    pub r2_per_mass: Vec<Vec<f64>>,
    pub r2_all_masses: Vec<f64>,
    pub unperturbed: Unperturbed,
    pub perturbed_orbits: usize,
    /// Wall-clock time of the grid, s (the one number that is not reproducible).
    pub wall_seconds: f64,
    /// The HDF5 file written, if any (set by the caller that writes it).
    pub out: Option<String>,
    pub approximations: &'static str,
    /// The axes of `points`: b (kpc) and |w| (km/s).
    #[serde(skip)]
    pub impact_parameters_kpc: Vec<f64>,
    #[serde(skip)]
    pub subhalo_speeds_km_s: Vec<f64>,
    /// Row-major over (M, b, |w|).
    #[serde(skip)]
    pub points: Vec<GridPoint>,
}

/// The (M, b, |w|) grid of `[flyby]` (`grid_*` keys; `geometry`), each point averaged over the
/// slow angles; `progress` is called once per finished point.
pub fn flyby_grid(
    s: &Scenario,
    progress: &(dyn Fn() + Sync),
) -> Result<FlybyGridReport, ReportError> {
    let setup = flyby_setup(s)?;
    let f = &s.flyby;
    let g = &f.grid;
    let axes = GridAxes {
        masses: log_spaced(g.mass_min, g.mass_max, g.masses),
        impact_parameters: linear_spaced(0.0, g.impact_parameter_max, g.impact_parameters),
        speeds: linear_spaced(0.0, g.speed_max, g.speeds),
    };
    let orbit = setup
        .unperturbed(f.encounter_time, g.slow_angles, &f.delays)
        .map_err(|e| unperturbed_error(s, e))?;
    check_span(&setup, &orbit)?;
    let profile = s.population().profile;
    let n = axes.masses.len() * axes.impact_parameters.len() * axes.speeds.len();
    let started = std::time::Instant::now();
    let grid = run_grid(&setup, &orbit, &profile, &axes, f.geometry, progress).map_err(|e| {
        encounter_error(
            s,
            e,
            "a larger subhaloes.scale_radius_factor (the grid's r_s(M)), a smaller \
             flyby.grid_mass_max_msun",
        )
    })?;
    let wall_seconds = started.elapsed().as_secs_f64();
    Ok(FlybyGridReport {
        command: "flyby-grid",
        scenario_source: s.source.clone(),
        bar: bar_description(s),
        geometry: geometry_name(f.geometry),
        profile: profile_name(profile.kind),
        masses_msun: grid.axes.masses.clone(),
        impact_parameters: grid.axes.impact_parameters.len(),
        impact_parameter_max_kpc: g.impact_parameter_max,
        subhalo_speeds: grid.axes.speeds.len(),
        subhalo_speed_max_km_s: g.speed_max,
        slow_angles: orbit.encounter_times.len(),
        delays_gyr: f.delays.iter().map(|&d| units::to_gyr(d)).collect(),
        r2_per_mass: grid.r2_per_mass,
        r2_all_masses: grid.r2_all,
        unperturbed: Unperturbed::of(&orbit),
        perturbed_orbits: n * orbit.encounter_times.len(),
        wall_seconds,
        out: None,
        approximations: APPROXIMATIONS,
        impact_parameters_kpc: grid.axes.impact_parameters,
        subhalo_speeds_km_s: grid.axes.speeds,
        points: grid.points,
    })
}

/// `erasure flyby-map`'s result, external units. Rows are masses, columns scale radii.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlybyMapReport {
    pub command: &'static str,
    pub scenario_source: String,
    pub bar: String,
    pub geometry: &'static str,
    pub profile: &'static str,
    pub subhalo_speed_km_s: f64,
    pub impact_parameter_over_scale_radius: f64,
    pub reference_delay_gyr: f64,
    pub half_width_kpc_km_s: f64,
    pub masses_msun: Vec<f64>,
    pub scale_radii_kpc: Vec<f64>,
    /// The scenario's r_s(M) per mass, kpc.
    pub scenario_scale_radius_kpc: Vec<f64>,
    /// |Delta I| / (2 Delta I_half) at the reference delay, mean over slow angles.
    pub delta_i_over_width: Vec<Vec<f64>>,
    /// |Delta I| / Delta I_half.
    pub delta_i_over_half_width: Vec<Vec<f64>>,
    /// Simulated Delta L_z at the reference delay, kpc km/s.
    pub delta_lz_sim_kpc_km_s: Vec<Vec<f64>>,
    /// Impulse-approximation Delta L_z, kpc km/s.
    pub delta_lz_impulse_kpc_km_s: Vec<Vec<f64>>,
    /// The HDF5 file written, if any (set by the caller that writes it).
    pub out: Option<String>,
    pub approximations: &'static str,
}

/// Delta I / Delta I_half over (M, r_s) of `[flyby]` (`map_*` keys) at b = b/r_s x r_s and the
/// flyby's |w| and geometry; `progress` is called once per finished point.
pub fn flyby_map(
    s: &Scenario,
    progress: &(dyn Fn() + Sync),
) -> Result<FlybyMapReport, ReportError> {
    let setup = flyby_setup(s)?;
    let f = &s.flyby;
    let m = &f.map;
    let masses = log_spaced(m.mass_min, m.mass_max, m.masses);
    let radii = log_spaced(m.scale_radius_min, m.scale_radius_max, m.scale_radii);
    let orbit = setup
        .unperturbed(f.encounter_time, f.grid.slow_angles, &[f.reference_delay])
        .map_err(|e| unperturbed_error(s, e))?;
    check_span(&setup, &orbit)?;
    let profile = s.population().profile;
    let map_axes = MapAxes {
        kind: profile.kind,
        masses: masses.clone(),
        scale_radii: radii.clone(),
        b_over_rs: m.impact_parameter_over_scale_radius,
        speed: f.subhalo_speed,
        geometry: f.geometry,
    };
    let points = run_map(&setup, &orbit, &map_axes, progress).map_err(|e| {
        encounter_error(
            s,
            e,
            "a larger flyby.map_scale_radius_min_kpc or \
             flyby.map_impact_parameter_over_scale_radius, a smaller flyby.map_mass_max_msun",
        )
    })?;
    let width = 2.0 * setup.resonance.half_width();
    let n_phi = ResonanceOrder::COROTATION.n_phi as f64;
    let nr = radii.len().max(1);
    let rows = |value: &dyn Fn(&GridPoint) -> f64| -> Vec<Vec<f64>> {
        points
            .chunks(nr)
            .map(|row| row.iter().map(value).collect())
            .collect()
    };
    Ok(FlybyMapReport {
        command: "flyby-map",
        scenario_source: s.source.clone(),
        bar: bar_description(s),
        geometry: geometry_name(f.geometry),
        profile: profile_name(profile.kind),
        subhalo_speed_km_s: f.subhalo_speed,
        impact_parameter_over_scale_radius: m.impact_parameter_over_scale_radius,
        reference_delay_gyr: units::to_gyr(f.reference_delay),
        half_width_kpc_km_s: setup.resonance.half_width(),
        scenario_scale_radius_kpc: masses.iter().map(|&mm| profile.scale_radius(mm)).collect(),
        masses_msun: masses,
        scale_radii_kpc: radii,
        delta_i_over_width: rows(&|p| p.delta_lz_sim[0].abs() / n_phi / width),
        delta_i_over_half_width: rows(&|p| 2.0 * (p.delta_lz_sim[0].abs() / n_phi / width)),
        delta_lz_sim_kpc_km_s: rows(&|p| p.delta_lz_sim[0]),
        delta_lz_impulse_kpc_km_s: rows(&|p| p.delta_lz_impulse),
        out: None,
        approximations: APPROXIMATIONS,
    })
}
