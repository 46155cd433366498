//! The paper's tables and constants, in one place, each with its source in
//! the paper (Davies, Dillamore, Belokurov & Necib 2026; by its LaTeX labels). Reports compare against these;
//! no other module restates them.

use crate::resonance::ResonanceOrder;

/// t_age, the age of the bar the paper compares t_diff with, Gyr (`sec:discussion`, "Timescale
/// of diffusion", Fig. `fig:timescale`: "an estimate for the bar age at t_age = 8 Gyr", after
/// Sanders et al. 2024); also the time of the paper's Delta I_rms(t) panel.
pub const BAR_AGE_GYR: f64 = 8.0;

/// B_P = ln(b_max^2 / kappa) - 1 with kappa = 1.62^2 1e-8 kpc^2 (Plummer, `sec:many_subhaloes`,
/// after eq. `eq:diffusion`: "= 27.15"), and the Appendix A value with kappa = 1.05^2 1e-8
/// ("B_0 = 28.02", the Hernquist r_s(M) inside the Plummer kick).
pub const B_PLUMMER: f64 = 27.15;
pub const B_HERNQUIST: f64 = 28.02;

/// The resonances of Table `tab:resonances` (n_phi = 2), in the table's order: co-rotation,
/// outer Lindblad, 1:1 and 3:2.
pub const TABLE1_RESONANCES: [(&str, ResonanceOrder); 4] = [
    ("CR", ResonanceOrder { n_r: 0, n_phi: 2 }),
    ("OLR", ResonanceOrder { n_r: 1, n_phi: 2 }),
    ("1:1", ResonanceOrder { n_r: 2, n_phi: 2 }),
    ("3:2", ResonanceOrder { n_r: 3, n_phi: 2 }),
];

/// Table `tab:resonances` as printed: Omega_p (km/s/kpc), then Delta I_half / Delta I_CR for
/// the resonances of [`TABLE1_RESONANCES`] (n_r = 0..3). The OLR at 40 km/s/kpc (printed 0.75)
/// computes to 0.742: see `cli/tests/cli/analytic_command.rs`.
pub const TABLE1_HALF_WIDTH_RATIOS: [(f64, [f64; 4]); 3] = [
    (35.0, [1.00, 0.72, 0.56, 0.46]),
    (40.0, [1.00, 0.75, 0.58, 0.48]),
    (45.0, [1.00, 0.76, 0.60, 0.50]),
];

/// The delays Delta t after closest approach of Table `tab:r2_scores`, Gyr (`sec:comparison_results`:
/// "Delta t = {0.000, 0.010, 0.025, 0.050, 0.100, 0.200} Gyr"); the scenario's default
/// `[flyby] delays_gyr`.
pub use crate::scenario::flyby::PAPER_DELAYS_GYR as TABLE2_DELAYS_GYR;

/// The subhalo masses of the rows of Table `tab:r2_scores`, M_sun (one decade each, 1e5..1e10).
pub const TABLE2_MASSES_MSUN: [f64; 6] = [1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Table `tab:r2_scores` as printed: R^2 per mass of [`TABLE2_MASSES_MSUN`] (rows 0..6) and
/// over all masses (row 6), per delay of [`TABLE2_DELAYS_GYR`].
pub const TABLE2_R2: [[f64; 6]; 7] = [
    [-3.45, 0.83, 0.94, 0.76, 0.67, -0.18],
    [-2.91, 0.79, 0.97, 0.79, 0.70, -0.13],
    [-1.80, 0.66, 0.97, 0.81, 0.70, -0.46],
    [-1.33, 0.26, 0.62, 0.66, 0.36, -3.86],
    [-4.17, -2.88, -3.12, 0.10, -1.21, -9.74],
    [-50.87, -24.50, -4.19, -2.52, -11.22, -26.84],
    [-0.08, 0.51, 0.71, 0.43, -1.59, -8.28],
];

/// Whether a flyby grid has Table `tab:r2_scores`'s layout (its six mass decades and its delays),
/// so that its R^2 can be set beside the printed one.
pub fn is_table2_layout(masses_msun: &[f64], delays_gyr: &[f64]) -> bool {
    masses_msun.len() == TABLE2_MASSES_MSUN.len()
        && masses_msun
            .iter()
            .zip(TABLE2_MASSES_MSUN)
            .all(|(m, p)| (m.log10() - p.log10()).abs() < 1e-9)
        && delays_gyr.len() == TABLE2_DELAYS_GYR.len()
        && delays_gyr
            .iter()
            .zip(TABLE2_DELAYS_GYR)
            .all(|(a, b)| (a - b).abs() < 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_layout_is_recognised_only_for_the_papers_masses_and_delays() {
        assert!(is_table2_layout(&TABLE2_MASSES_MSUN, &TABLE2_DELAYS_GYR));
        assert!(!is_table2_layout(
            &TABLE2_MASSES_MSUN[..5],
            &TABLE2_DELAYS_GYR
        ));
        assert!(!is_table2_layout(&TABLE2_MASSES_MSUN, &[0.0, 0.01]));
        let mut shifted = TABLE2_MASSES_MSUN;
        shifted[2] = 2e7;
        assert!(!is_table2_layout(&shifted, &TABLE2_DELAYS_GYR));
    }
}
