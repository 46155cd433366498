//! Cored logarithmic halo, paper eq. `logarithmic`: Phi_0(r) = (v0^2/2) ln(r_core^2 + r^2).

/// The cored logarithmic potential. `v0` in km/s (the flat rotation speed), `r_core` in kpc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoredLogHalo {
    pub v0: f64,
    pub r_core: f64,
}

impl CoredLogHalo {
    pub fn new(v0: f64, r_core: f64) -> Self {
        Self { v0, r_core }
    }

    /// Phi_0(r) = (v0^2/2) ln(r_core^2 + r^2), (km/s)^2, r in kpc.
    pub fn potential(&self, r: f64) -> f64 {
        0.5 * self.v0 * self.v0 * (self.r_core * self.r_core + r * r).ln()
    }

    /// Radial force per unit mass, -dPhi_0/dr = -v0^2 r / (r^2 + r_core^2), (km/s)^2/kpc
    /// (negative: inward).
    pub fn radial_force(&self, r: f64) -> f64 {
        -self.v0 * self.v0 * r / (r * r + self.r_core * self.r_core)
    }

    /// Circular velocity v_c(R) = v0 R / sqrt(R^2 + r_core^2), km/s.
    pub fn circular_velocity(&self, r: f64) -> f64 {
        self.v0 * r / (r * r + self.r_core * self.r_core).sqrt()
    }

    /// Angular frequency Omega(R) = v_c/R = v0 / sqrt(R^2 + r_core^2), km/s/kpc.
    pub fn angular_frequency(&self, r: f64) -> f64 {
        self.v0 / (r * r + self.r_core * self.r_core).sqrt()
    }

    /// Epicyclic frequency kappa(R), from kappa^2 = R dOmega^2/dR + 4 Omega^2
    /// = v0^2 (2 R^2 + 4 r_core^2) / (R^2 + r_core^2)^2, km/s/kpc (sqrt 2 Omega for R >> r_core).
    pub fn epicyclic_frequency(&self, r: f64) -> f64 {
        let s = r * r + self.r_core * self.r_core;
        self.v0 * (2.0 * r * r + 4.0 * self.r_core * self.r_core).sqrt() / s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_minus_the_gradient_of_the_potential() {
        let halo = CoredLogHalo::new(230.0, 0.1);
        for &r in &[0.05, 0.3, 2.0, 6.57, 40.0] {
            let h = 1e-5 * r;
            let fd = -(halo.potential(r + h) - halo.potential(r - h)) / (2.0 * h);
            assert!(
                (halo.radial_force(r) - fd).abs() < 1e-6 * fd.abs(),
                "r = {r}"
            );
            assert!(
                (halo.circular_velocity(r).powi(2) + r * halo.radial_force(r)).abs()
                    < 1e-9 * 230f64.powi(2)
            );
        }
    }

    #[test]
    fn epicyclic_frequency_follows_its_definition_and_flat_limit() {
        let halo = CoredLogHalo::new(230.0, 0.1);
        for &r in &[0.05, 0.5, 6.57] {
            let h = 1e-5 * r;
            let om2 = |x: f64| halo.angular_frequency(x).powi(2);
            let k2 = r * (om2(r + h) - om2(r - h)) / (2.0 * h) + 4.0 * om2(r);
            assert!(
                (halo.epicyclic_frequency(r).powi(2) / k2 - 1.0).abs() < 1e-7,
                "r = {r}"
            );
        }
        let r = 1.0e3;
        assert!(
            (halo.epicyclic_frequency(r) / halo.angular_frequency(r) - 2f64.sqrt()).abs() < 1e-7
        );
    }
}
