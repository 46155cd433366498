//! The orbit figures (`fig:resonance`, `fig:orbits`, `fig:orbits_more`), drawn from
//! `report::orbits`.

use super::super::plot::{Axis, Chart, Contours, Figure, Legend, Series};
use crate::report::orbits::{FlybyOrbit, ResonancePanel, SampledOrbit};

fn orbit_points(o: &SampledOrbit, from_gyr: f64, to_gyr: f64) -> Vec<(f64, f64)> {
    o.times_gyr
        .iter()
        .zip(o.x_bar_kpc.iter().zip(&o.y_bar_kpc))
        .filter(|(t, _)| **t >= from_gyr && **t <= to_gyr)
        .map(|(_, (&x, &y))| (x, y))
        .collect()
}

/// `fig:resonance`: the flyby star's unperturbed orbit in the bar frame over the host's
/// equipotentials in the plane, one panel per bar.
pub fn fig_resonance(panels: &[ResonancePanel], note: &str) -> Figure {
    let charts = panels
        .iter()
        .map(|p| {
            let half = p.potential.x_kpc.last().copied().unwrap_or(10.0);
            let end = p.orbit.times_gyr.last().copied().unwrap_or(0.0);
            let bar_name = p.bar.split(" (").next().unwrap_or(&p.bar).to_string();
            Chart::new(
                &format!(
                    "{bar_name}: tau_lib = {:.2} Gyr, dv = {} km/s",
                    p.libration_period_gyr, p.speed_offset_km_s
                ),
                Axis::linear("x' along the bar's major axis [kpc]").with_range(-half, half),
                Axis::linear("y' [kpc]").with_range(-half, half),
            )
            .with_legend(Legend::LowerLeft)
            .with_contours(Contours {
                x: p.potential.x_kpc.clone(),
                y: p.potential.y_kpc.clone(),
                z: p.potential.phi_km2_s2.clone(),
                levels: p.potential.levels_km2_s2.clone(),
                label: "equipotentials of halo + bar (z = 0)".into(),
                colour: 2,
                dashed: false,
            })
            .with(Series::line(
                &format!("orbit over {end:.0} Gyr (bar frame)"),
                7,
                orbit_points(&p.orbit, 0.0, end),
            ))
        })
        .collect();
    Figure {
        name: "fig_resonance".into(),
        note: format!(
            "{note}Frame rotating with the bar (major axis along x'); the star starts at (0, r_CR, 0), r_CR = {:.2} kpc.",
            panels.first().map_or(f64::NAN, |p| p.corotation_radius_kpc)
        ),
        columns: 2,
        row_height: 640,
        panels: charts,
    }
}

fn orbit_title(o: &FlybyOrbit) -> String {
    format!(
        "{}, M = {:.0e}, f_s = {}: Delta I / width = {:.3}",
        o.geometry.replace('_', "-"),
        o.subhalo_mass_msun,
        o.scale_radius_factor,
        o.delta_i_over_width
    )
}

/// One orbit panel: the unperturbed orbit (grey), the perturbed orbit after the encounter
/// (colour) and the subhalo's position at closest approach, in the bar frame.
fn orbit_panel(o: &FlybyOrbit, colour: usize) -> Chart {
    let end = o.perturbed.times_gyr.last().copied().unwrap_or(0.0);
    let lim = 10.0;
    let (sx, sy, _) = o.subhalo_at_encounter_bar_kpc;
    Chart::new(
        &orbit_title(o),
        Axis::linear("x' (bar frame) [kpc]").with_range(-lim, lim),
        Axis::linear("y' [kpc]").with_range(-lim, lim),
    )
    .with_legend(Legend::LowerLeft)
    .with(Series::line(
        "unperturbed",
        6,
        orbit_points(&o.unperturbed, 0.0, end),
    ))
    .with(Series::line(
        &format!("after the encounter at {:.1} Gyr", o.encounter_time_gyr),
        colour,
        orbit_points(&o.perturbed, o.encounter_time_gyr, end),
    ))
    .with(Series::points(
        "subhalo at closest approach",
        7,
        vec![(sx, sy)],
    ))
}

fn time_panel(
    title: &str,
    y: &str,
    orbits: &[(&FlybyOrbit, usize)],
    f: impl Fn(&SampledOrbit) -> &Vec<f64>,
) -> Chart {
    let mut chart =
        Chart::new(title, Axis::linear("t [Gyr]"), Axis::linear(y)).with_legend(Legend::LowerLeft);
    if let Some((o, _)) = orbits.first() {
        chart = chart.with(Series::line(
            "unperturbed",
            6,
            o.unperturbed
                .times_gyr
                .iter()
                .copied()
                .zip(f(&o.unperturbed).iter().copied())
                .collect(),
        ));
    }
    for (o, c) in orbits {
        chart = chart.with(Series::line(
            &format!(
                "{}, M = {:.0e}, f_s = {}",
                o.geometry.replace('_', "-"),
                o.subhalo_mass_msun,
                o.scale_radius_factor
            ),
            *c,
            o.perturbed
                .times_gyr
                .iter()
                .copied()
                .zip(f(&o.perturbed).iter().copied())
                .collect(),
        ));
    }
    chart
}

/// `fig:orbits`: vertical (red) and in-plane (blue) encounters at b = r_s, two concentrations
/// each; then L_z(t) and E_J(t) of all four.
pub fn fig_orbits(orbits: &[FlybyOrbit], note: &str) -> Figure {
    let colour = |o: &FlybyOrbit| if o.geometry == "vertical" { 4 } else { 5 };
    let mut panels: Vec<Chart> = orbits.iter().map(|o| orbit_panel(o, colour(o))).collect();
    let all: Vec<(&FlybyOrbit, usize)> = orbits
        .iter()
        .enumerate()
        .map(|(i, o)| (o, [4, 0, 5, 1][i % 4]))
        .collect();
    panels.push(time_panel(
        "z-component of the angular momentum",
        "L_z [kpc km/s]",
        &all,
        |o| &o.lz_kpc_km_s,
    ));
    panels.push(time_panel(
        "Jacobi integral of the host, change since t = 0",
        "E_J(t) - E_J(0) [(km/s)^2]",
        &all,
        |o| &o.jacobi_change_km2_s2,
    ));
    Figure {
        name: "fig_orbits".into(),
        note: format!(
            "{note}b = r_s, |w| = {} km/s; orbits in the frame rotating with the bar; Delta I at t_enc + {} Gyr, width = 2 Delta I_half. Host: halo + {}.",
            orbits.first().map_or(f64::NAN, |o| o.subhalo_speed_km_s),
            orbits.first().map_or(f64::NAN, |o| o.reference_delay_gyr),
            orbits.first().map_or("?", |o| o.bar.as_str())
        ),
        columns: 2,
        row_height: 560,
        panels,
    }
}

/// `fig:orbits_more`: vertical encounters over masses and concentrations.
pub fn fig_orbits_more(orbits: &[FlybyOrbit], note: &str) -> Figure {
    Figure {
        name: "fig_orbits_more".into(),
        note: format!(
            "{note}Vertical encounters, b = r_s, w0 = {} km/s, r_s = f_s r_s(M); grey: unperturbed, red: after the encounter; Delta I at t_enc + {} Gyr, width = 2 Delta I_half. Host: halo + {}.",
            orbits.first().map_or(f64::NAN, |o| o.subhalo_speed_km_s),
            orbits.first().map_or(f64::NAN, |o| o.reference_delay_gyr),
            orbits.first().map_or("?", |o| o.bar.as_str())
        ),
        columns: 2,
        row_height: 520,
        panels: orbits.iter().map(|o| orbit_panel(o, 4)).collect(),
    }
}
