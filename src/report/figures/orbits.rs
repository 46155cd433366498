//! The sampled orbits of `fig:resonance`, `fig:orbits` and `fig:orbits_more`: the resonant orbit
//! in both bars, and 1e9 and 1e10 M_sun flybys of the star in the Ferrers bar at b = r_s.

use super::FigureDataError;
use crate::orbit::flyby::Geometry;
use crate::report::orbits::{FlybyOrbit, OrbitCase, ResonancePanel, flyby_orbit, resonance_orbit};
use crate::scenario::Scenario;
use toml::Value;

/// The orbits of the three orbit figures.
#[derive(Clone, Debug)]
pub struct OrbitFigures {
    /// `fig:resonance`: the analytic bar, then the Ferrers bar.
    pub resonance: Vec<ResonancePanel>,
    /// `fig:orbits`: vertical then in-plane encounters of 1e9 M_sun, f_s = 1 and 0.5 each.
    pub main: Vec<FlybyOrbit>,
    /// `fig:orbits_more`: vertical encounters of 1e9 and 1e10 M_sun, f_s = 1, 0.5, 0.25, 0.1.
    pub more: Vec<FlybyOrbit>,
}

/// A flyby at b = r_s and |w| = 200 km/s, the paper's Fig. 6 and 7 encounters.
fn orbit_case(mass_msun: f64, scale_radius_factor: f64, geometry: Geometry) -> OrbitCase {
    OrbitCase {
        mass_msun,
        scale_radius_factor,
        b_over_rs: 1.0,
        speed_km_s: 200.0,
        geometry,
    }
}

/// The orbits of [`OrbitFigures`] for `base` (its bar replaced by each model in turn).
pub fn orbit_figures(base: &Scenario) -> Result<OrbitFigures, FigureDataError> {
    let bar = |model: &str| base.with_override("bar.model", Value::String(model.into()));
    let (analytic_bar, ferrers) = (bar("analytic")?, bar("ferrers")?);
    let resonance = vec![resonance_orbit(&analytic_bar)?, resonance_orbit(&ferrers)?];
    let main = [
        (Geometry::Vertical, 1.0),
        (Geometry::Vertical, 0.5),
        (Geometry::InPlane, 1.0),
        (Geometry::InPlane, 0.5),
    ]
    .iter()
    .map(|&(g, f)| flyby_orbit(&ferrers, &orbit_case(1e9, f, g)))
    .collect::<Result<_, _>>()?;
    let more = [1e9, 1e10]
        .iter()
        .flat_map(|&m| [1.0, 0.5, 0.25, 0.1].map(|f| (m, f)))
        .map(|(m, f)| flyby_orbit(&ferrers, &orbit_case(m, f, Geometry::Vertical)))
        .collect::<Result<_, _>>()?;
    Ok(OrbitFigures {
        resonance,
        main,
        more,
    })
}
