//! What `report::analytic` and `report::ferrers_fit` share about a bar: the resonance it places
//! ([`bar_resonance`], one definition for every bar comparison), that resonance as a report
//! block ([`ResonanceBlock`]), and the name of its normalisation. Its own module so that the
//! analytic report can call the Ferrers fit without the fit importing the analytic report back.

use crate::galaxy::BarNormalisation;
use crate::resonance::Resonance;
use crate::scenario::Scenario;
use crate::units;
use serde::Serialize;

/// The resonance of `[resonance]` in the scenario's bar.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResonanceBlock {
    pub n_r: i32,
    pub n_phi: i32,
    /// r_res the analytic model uses (flat-curve form for the analytic bar; the root in the full
    /// potential for a Ferrers bar), kpc.
    pub radius_kpc: f64,
    /// The exact root in the cored halo (Ferrers bar: the same root), kpc.
    pub radius_exact_kpc: f64,
    /// The halo's v_c(r_res), km/s (what alpha uses).
    pub circular_velocity_km_s: f64,
    /// |alpha| (eq. `alpha`), kpc^-2.
    pub alpha_per_kpc2: f64,
    /// epsilon (eq. `eq:epsilon`), (km/s)^2.
    pub epsilon_km2_s2: f64,
    /// Delta I_half = sqrt(4 epsilon/|alpha|), kpc km/s.
    pub half_width_kpc_km_s: f64,
    /// tau_lib = 2 pi/sqrt(|alpha| epsilon), Gyr.
    pub libration_period_gyr: f64,
}

impl ResonanceBlock {
    /// The block of a resonance.
    pub fn of(res: &Resonance) -> Self {
        Self {
            n_r: res.order.n_r,
            n_phi: res.order.n_phi,
            radius_kpc: res.radius,
            radius_exact_kpc: res.radius_exact,
            circular_velocity_km_s: res.circular_velocity,
            alpha_per_kpc2: res.alpha.abs(),
            epsilon_km2_s2: res.epsilon,
            half_width_kpc_km_s: res.half_width(),
            libration_period_gyr: units::to_gyr(res.libration_period()),
        }
    }
}

/// The `[bar] normalisation` value as written in a scenario file.
pub fn normalisation_name(n: BarNormalisation) -> &'static str {
    match n {
        BarNormalisation::Corotation => "corotation",
        BarNormalisation::AsPrinted => "as_printed",
    }
}

/// The resonance of `[resonance]` with the bar `scenario` describes: the one definition every
/// bar comparison uses ([`Scenario::resonance`]: flat-curve r_res and epsilon = |Phi_b(r_res)|
/// for the analytic bar; the root in the full potential and the m = 2 amplitude there for a
/// Ferrers bar).
pub fn bar_resonance(scenario: &Scenario) -> Result<Resonance, String> {
    scenario.resonance().map_err(|e| e.to_string())
}
