//! The analytic quadrupole bar, paper eqs. `eq:bar_potential`, `bar_radial`, docs/design.md 2.1:
//! dPhi(r, phi, t) = Phi_b(r) cos[2(phi - Omega_p t)].

use super::CoredLogHalo;

/// Which radial profile Phi_b(r) to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BarNormalisation {
    /// Chiba, Friske & Schoenrich (2021): Phi_b(r) = -(A v0^2/2) (r/r_CR)^2 ((r_CR + r_b)/(r + r_b))^5,
    /// so |Phi_b(r_CR)| = A v0^2 / 2, as the paper's definition of A requires. The default.
    Corotation,
    /// The paper's printed `bar_radial` taken literally with r in kpc:
    /// Phi_b(r) = -(A v0^2/2) r^2/(r + r_b)^5 (dimensionally inconsistent; the kpc^-3 is dropped).
    AsPrinted,
}

/// The analytic bar. `strength` is A (dimensionless), `scale_length` r_b in kpc,
/// `pattern_speed` Omega_p in km/s/kpc, `v0` the halo's flat speed (km/s) and
/// `corotation_radius` r_CR = v0/Omega_p in kpc (the paper's flat-curve co-rotation radius,
/// eq. `eq:res_radius` with n_r = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticBar {
    pub strength: f64,
    pub scale_length: f64,
    pub pattern_speed: f64,
    pub normalisation: BarNormalisation,
    pub v0: f64,
    pub corotation_radius: f64,
}

impl AnalyticBar {
    /// A bar in `halo`; r_CR is the flat-curve co-rotation radius v0/Omega_p.
    pub fn new(
        strength: f64,
        scale_length: f64,
        pattern_speed: f64,
        normalisation: BarNormalisation,
        halo: &CoredLogHalo,
    ) -> Self {
        Self {
            strength,
            scale_length,
            pattern_speed,
            normalisation,
            v0: halo.v0,
            corotation_radius: halo.v0 / pattern_speed,
        }
    }

    /// The constant C in Phi_b(r) = -C r^2 / (r + r_b)^5.
    fn coefficient(&self) -> f64 {
        let half_a_v0sq = 0.5 * self.strength * self.v0 * self.v0;
        match self.normalisation {
            BarNormalisation::Corotation => {
                let r_cr = self.corotation_radius;
                half_a_v0sq * (r_cr + self.scale_length).powi(5) / (r_cr * r_cr)
            }
            BarNormalisation::AsPrinted => half_a_v0sq,
        }
    }

    /// Phi_b(r), (km/s)^2 (negative).
    pub fn radial_amplitude(&self, r: f64) -> f64 {
        -self.coefficient() * r * r / (r + self.scale_length).powi(5)
    }

    /// dPhi_b/dr = -C r (2 r_b - 3 r) / (r + r_b)^6, (km/s)^2/kpc.
    pub fn radial_amplitude_derivative(&self, r: f64) -> f64 {
        let rb = self.scale_length;
        -self.coefficient() * r * (2.0 * rb - 3.0 * r) / (r + rb).powi(6)
    }

    /// The bar potential Phi_b(r) cos[2(phi - Omega_p t)] in the plane, (km/s)^2; t in internal time.
    pub fn potential(&self, r: f64, phi: f64, t: f64) -> f64 {
        self.radial_amplitude(r) * (2.0 * (phi - self.pattern_speed * t)).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fiducial(normalisation: BarNormalisation) -> AnalyticBar {
        AnalyticBar::new(
            0.02,
            1.6,
            35.0,
            normalisation,
            &CoredLogHalo::new(230.0, 0.1),
        )
    }

    #[test]
    fn corotation_normalisation_gives_a_v0_squared_over_two_at_corotation() {
        let bar = fiducial(BarNormalisation::Corotation);
        let phi = bar.radial_amplitude(bar.corotation_radius);
        assert!((phi + 0.5 * 0.02 * 230.0 * 230.0).abs() < 1e-9, "{phi}");
    }

    #[test]
    fn both_normalisations_share_the_radial_shape() {
        let (c, p) = (
            fiducial(BarNormalisation::Corotation),
            fiducial(BarNormalisation::AsPrinted),
        );
        let ratio = c.radial_amplitude(3.0) / p.radial_amplitude(3.0);
        for &r in &[0.5, 6.57, 11.2, 20.0] {
            assert!((c.radial_amplitude(r) / p.radial_amplitude(r) / ratio - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let bar = fiducial(BarNormalisation::Corotation);
        for &r in &[0.3, 1.0, 3.2, 6.57, 15.0] {
            let h = 1e-5 * r;
            let fd = (bar.radial_amplitude(r + h) - bar.radial_amplitude(r - h)) / (2.0 * h);
            assert!(
                (bar.radial_amplitude_derivative(r) - fd).abs() < 1e-6 * fd.abs().max(1e-3),
                "r = {r}"
            );
        }
    }
}
