//! Orbits for the paper's orbit figures (`fig:resonance`, `fig:orbits`, `fig:orbits_more`):
//! the flyby star of docs/design.md 2.6 (`report::flyby::flyby_setup`) sampled along its whole
//! orbit, with and without a subhalo, in the frame rotating with the bar, beside the change of
//! slow action the flyby report measures for the same encounter.
//!
//! The trajectories are integrated here with the flyby code's pieces (`FlybySetup::place_subhalo`,
//! the host and subhalo potentials, DOP853 at `[flyby] tolerance`, the same step window around
//! closest approach as `FlybySetup::perturbed`), only with many output times; Delta I itself
//! comes from `FlybySetup::perturbed`, the number `erasure flyby` prints, so the label of each
//! orbit is the flyby report's own.
//!
//! Bar frame: x' = R_z(-Omega_p t) x, the bar's major axis along x' (it lies along x at t = 0 and
//! turns at Omega_p in the star's sense).

use super::ReportError;
use super::flyby::{flyby_setup, geometry_name};
use crate::orbit::dop853::{Dop853, StepWindow};
use crate::orbit::flyby::{Encounter, FlybySetup, Geometry};
use crate::orbit::potential::{CentreFrame, Potential, Sum, equations_of_motion, to_bar_frame};
use crate::resonance::ResonanceOrder;
use crate::scenario::Scenario;
use crate::subhalo::KickFrame;
use crate::units;
use nalgebra::Vector3;
use serde::Serialize;

/// An orbit sampled at `times_gyr`: positions in the bar frame (kpc), height z (kpc), L_z
/// (kpc km/s) and the host-only Jacobi integral E_J = v^2/2 + Phi - Omega_p L_z ((km/s)^2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampledOrbit {
    pub times_gyr: Vec<f64>,
    pub x_bar_kpc: Vec<f64>,
    pub y_bar_kpc: Vec<f64>,
    pub z_kpc: Vec<f64>,
    pub lz_kpc_km_s: Vec<f64>,
    pub jacobi_km2_s2: Vec<f64>,
    /// E_J(t) - E_J(0), (km/s)^2.
    pub jacobi_change_km2_s2: Vec<f64>,
}

/// The potential of the host in the plane z = 0 at t = 0 (then the bar frame is the inertial
/// one), (km/s)^2, on the nodes (x_kpc[i], y_kpc[j]): `phi[j][i]`; `levels` are evenly spaced
/// between its extremes on the disc R <= the grid's half-width.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanePotential {
    pub x_kpc: Vec<f64>,
    pub y_kpc: Vec<f64>,
    pub phi_km2_s2: Vec<Vec<f64>>,
    pub levels_km2_s2: Vec<f64>,
}

/// One bar's panel of `fig:resonance`: the unperturbed flyby star over the host's equipotentials.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResonancePanel {
    /// The bar in words (`report::flyby::bar_description`).
    pub bar: String,
    pub corotation_radius_kpc: f64,
    pub speed_offset_km_s: f64,
    pub libration_period_gyr: f64,
    pub orbit: SampledOrbit,
    pub potential: PlanePotential,
}

/// A flyby to draw: M (M_sun), r_s = f_s r_s(M) of the scenario, b = `b_over_rs` r_s, |w| km/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCase {
    pub mass_msun: f64,
    pub scale_radius_factor: f64,
    pub b_over_rs: f64,
    pub speed_km_s: f64,
    pub geometry: Geometry,
}

/// A perturbed orbit and the unperturbed one, with the encounter and its measured Delta I.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlybyOrbit {
    pub subhalo_mass_msun: f64,
    pub scale_radius_factor: f64,
    pub scale_radius_kpc: f64,
    pub impact_parameter_kpc: f64,
    pub subhalo_speed_km_s: f64,
    pub geometry: &'static str,
    pub encounter_time_gyr: f64,
    pub reference_delay_gyr: f64,
    /// Delta I / (2 Delta I_half) at t_enc + the reference delay (signed), from
    /// `FlybySetup::perturbed`.
    pub delta_i_over_width: f64,
    pub half_width_kpc_km_s: f64,
    pub perturbed: SampledOrbit,
    pub unperturbed: SampledOrbit,
    /// The subhalo's position at closest approach in the bar frame, kpc.
    pub subhalo_at_encounter_bar_kpc: (f64, f64, f64),
    /// The bar in words (`report::flyby::bar_description`).
    pub bar: String,
}

/// Output times: every `coarse` over [0, duration] and every coarse/20 within `fine` of
/// `centre`, sorted.
fn output_times(duration: f64, coarse: f64, centre: Option<(f64, f64)>) -> Vec<f64> {
    let n = (duration / coarse).ceil() as usize;
    let mut t: Vec<f64> = (0..=n).map(|i| (i as f64 * coarse).min(duration)).collect();
    if let Some((c, half)) = centre {
        let dt = coarse / 20.0;
        let m = (2.0 * half / dt).ceil() as usize;
        t.extend(
            (0..=m)
                .map(|i| c - half + i as f64 * dt)
                .filter(|&x| x > 0.0 && x < duration),
        );
    }
    t.sort_by(f64::total_cmp);
    t.dedup();
    t
}

fn sample(setup: &FlybySetup, times: &[f64], states: &[[f64; 6]]) -> SampledOrbit {
    let omega = setup.host.bar.pattern_speed();
    let mut o = SampledOrbit {
        times_gyr: Vec::with_capacity(times.len()),
        x_bar_kpc: Vec::with_capacity(times.len()),
        y_bar_kpc: Vec::with_capacity(times.len()),
        z_kpc: Vec::with_capacity(times.len()),
        lz_kpc_km_s: Vec::with_capacity(times.len()),
        jacobi_km2_s2: Vec::with_capacity(times.len()),
        jacobi_change_km2_s2: Vec::with_capacity(times.len()),
    };
    let y0 = setup.initial_state();
    let e0 = setup.host.jacobi(
        &Vector3::new(y0[0], y0[1], y0[2]),
        &Vector3::new(y0[3], y0[4], y0[5]),
        0.0,
    );
    for (&t, y) in times.iter().zip(states) {
        let x = Vector3::new(y[0], y[1], y[2]);
        let v = Vector3::new(y[3], y[4], y[5]);
        let xb = to_bar_frame(&x, omega * t);
        o.times_gyr.push(units::to_gyr(t));
        o.x_bar_kpc.push(xb.x);
        o.y_bar_kpc.push(xb.y);
        o.z_kpc.push(x.z);
        o.lz_kpc_km_s.push(x.x * v.y - x.y * v.x);
        let e = setup.host.jacobi(&x, &v, t);
        o.jacobi_km2_s2.push(e);
        o.jacobi_change_km2_s2.push(e - e0);
    }
    o
}

fn integrate(
    setup: &FlybySetup,
    potential: &dyn Potential,
    windows: &[StepWindow],
    times: &[f64],
) -> Result<Vec<[f64; 6]>, ReportError> {
    Ok(Dop853::with_tolerance(setup.tolerance)
        .integrate(
            equations_of_motion(potential),
            0.0,
            setup.initial_state(),
            setup.duration,
            windows,
            times,
        )?
        .outputs)
}

/// The host's potential in the plane on a `n` x `n` grid over [-half, half]^2 at t = 0.
fn plane_potential(setup: &FlybySetup, half: f64, n: usize, levels: usize) -> PlanePotential {
    let nodes: Vec<f64> = (0..n)
        .map(|i| -half + 2.0 * half * i as f64 / (n - 1) as f64)
        .collect();
    let phi: Vec<Vec<f64>> = nodes
        .iter()
        .map(|&y| {
            nodes
                .iter()
                .map(|&x| setup.host.potential(&Vector3::new(x, y, 0.0), 0.0))
                .collect()
        })
        .collect();
    // levels through evenly spaced radii on the bar's major axis: the halo's logarithmic
    // potential would crowd levels evenly spaced in Phi into the centre
    let levels_km2_s2 = (1..=levels)
        .map(|k| {
            let r = half * k as f64 / (levels + 1) as f64;
            setup.host.potential(&Vector3::new(r, 0.0, 0.0), 0.0)
        })
        .collect();
    PlanePotential {
        x_kpc: nodes.clone(),
        y_kpc: nodes,
        phi_km2_s2: phi,
        levels_km2_s2,
    }
}

/// `fig:resonance` for the scenario's `[bar]`: the flyby star (speed offset `[flyby]
/// speed_offset_km_s`, the paper's 10 km/s) over `[flyby] duration_gyr` in the bar frame, sampled
/// every 2 Myr, over 11 equipotentials of the host in the plane.
pub fn resonance_orbit(s: &Scenario) -> Result<ResonancePanel, ReportError> {
    let setup = flyby_setup(s)?;
    let times = output_times(setup.duration, units::from_gyr(0.002), None);
    let states = integrate(&setup, &setup.host, &[], &times)?;
    let r = setup.star_radius;
    Ok(ResonancePanel {
        bar: super::flyby::bar_description(s),
        corotation_radius_kpc: r,
        speed_offset_km_s: s.flyby.speed_offset,
        libration_period_gyr: units::to_gyr(setup.resonance.libration_period()),
        orbit: sample(&setup, &times, &states),
        potential: plane_potential(&setup, 1.5 * r, 121, 11),
    })
}

/// One flyby of `case` at `[flyby] encounter_time_gyr` (one slow angle), the orbit sampled every
/// 5 Myr and every 0.25 Myr within 0.1 Gyr of closest approach, and Delta I at `[flyby]
/// reference_delay_gyr`.
pub fn flyby_orbit(s: &Scenario, case: &OrbitCase) -> Result<FlybyOrbit, ReportError> {
    let setup = flyby_setup(s)?;
    let f = &s.flyby;
    let mut profile = s.population().profile;
    profile.scale_radius_factor *= case.scale_radius_factor;
    let r_s = profile.scale_radius(case.mass_msun);
    let encounter = Encounter {
        kind: profile.kind,
        mass: case.mass_msun,
        scale_radius: r_s,
        impact_parameter: case.b_over_rs * r_s,
        speed: case.speed_km_s,
        geometry: case.geometry,
    };
    let orbit = setup.unperturbed(f.encounter_time, 1, &[f.reference_delay])?;
    let t_enc = orbit.encounter_times[0];
    if t_enc + f.reference_delay > setup.duration {
        return Err(ReportError::FlybySpan(format!(
            "flyby.encounter_time_gyr + flyby.reference_delay_gyr ({:.3} Gyr) is after the end of \
             the run (flyby.duration_gyr = {:.3} Gyr)",
            units::to_gyr(t_enc + f.reference_delay),
            units::to_gyr(setup.duration)
        )));
    }
    let outcome = setup.perturbed(&encounter, &orbit, 0, setup.duration)?;
    let (subhalo, _, u) = setup.place_subhalo(&encounter, &orbit.encounter_states[0], t_enc);
    // the same step window as FlybySetup::perturbed
    let crossing = (encounter.impact_parameter.powi(2) + r_s.powi(2))
        .sqrt()
        .max(1e-3)
        / u.norm().max(1e-6);
    let window = StepWindow {
        start: (t_enc - 30.0 * crossing).max(0.0),
        end: (t_enc + 30.0 * crossing).min(setup.duration),
        max_step: 0.1 * crossing,
    };
    let near = units::from_gyr(0.1);
    let times = output_times(setup.duration, units::from_gyr(0.005), Some((t_enc, near)));
    let perturbed = match setup.frame {
        KickFrame::FixedCentre => {
            integrate(&setup, &Sum(setup.host.clone(), subhalo), &[window], &times)?
        }
        KickFrame::GalacticCentre => integrate(
            &setup,
            &Sum(setup.host.clone(), CentreFrame(subhalo)),
            &[window],
            &times,
        )?,
    };
    let unperturbed = integrate(&setup, &setup.host, &[], &times)?;
    let omega = setup.host.bar.pattern_speed();
    let at = to_bar_frame(&subhalo.position(t_enc), omega * t_enc);
    let n_phi = ResonanceOrder::COROTATION.n_phi as f64;
    let half_width = setup.resonance.half_width();
    Ok(FlybyOrbit {
        subhalo_mass_msun: case.mass_msun,
        scale_radius_factor: case.scale_radius_factor,
        scale_radius_kpc: r_s,
        impact_parameter_kpc: encounter.impact_parameter,
        subhalo_speed_km_s: case.speed_km_s,
        geometry: geometry_name(case.geometry),
        encounter_time_gyr: units::to_gyr(t_enc),
        reference_delay_gyr: units::to_gyr(f.reference_delay),
        delta_i_over_width: outcome.delta_lz_sim[0] / n_phi / (2.0 * half_width),
        half_width_kpc_km_s: half_width,
        perturbed: sample(&setup, &times, &perturbed),
        unperturbed: sample(&setup, &times, &unperturbed),
        subhalo_at_encounter_bar_kpc: (at.x, at.y, at.z),
        bar: super::flyby::bar_description(s),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without a subhalo's effect (M -> tiny) the perturbed orbit is the unperturbed one and
    /// Delta I vanishes; the host-only Jacobi integral of the unperturbed orbit is conserved to
    /// the integrator's tolerance (1e-12 relative per step: 1e-7 over the run is generous).
    #[test]
    fn a_negligible_subhalo_leaves_the_orbit_alone() {
        let s = crate::scenario::load(None).unwrap();
        let case = OrbitCase {
            mass_msun: 1e-6,
            scale_radius_factor: 1.0,
            b_over_rs: 1.0,
            speed_km_s: 200.0,
            geometry: Geometry::Vertical,
        };
        let o = flyby_orbit(&s, &case).unwrap();
        assert!(
            o.delta_i_over_width.abs() < 1e-9,
            "{}",
            o.delta_i_over_width
        );
        let dx = o
            .perturbed
            .x_bar_kpc
            .iter()
            .zip(&o.unperturbed.x_bar_kpc)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(dx < 1e-6, "{dx}");
        let e = &o.unperturbed.jacobi_km2_s2;
        let drift = e
            .iter()
            .map(|v| ((v - e[0]) / e[0]).abs())
            .fold(0.0, f64::max);
        assert!(drift < 1e-7, "{drift}");
        // a 1e9 M_sun subhalo at b = r_s does change L_z at the reference delay
        let big = flyby_orbit(
            &s,
            &OrbitCase {
                mass_msun: 1e9,
                ..case
            },
        )
        .unwrap();
        assert!(
            big.delta_i_over_width.abs() > 1e-3,
            "{}",
            big.delta_i_over_width
        );
    }
}
