//! Relative velocities of subhaloes and the star (paper eq. `eq:f(u)`, Appendices B-C, DESIGN.md 2.4).
//! Subhalo velocities w are an isotropic Maxwellian of dispersion sigma; the star moves with
//! v_star e_phi; u = w - v_star e_phi.

/// The relative-velocity law. `sigma` and `star_speed` (v_*) in km/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelativeVelocityLaw {
    pub sigma: f64,
    pub star_speed: f64,
}

impl RelativeVelocityLaw {
    /// f(u), eq. `eq:f(u)`, per km/s; integrates to 1 over u in [0, inf).
    pub fn speed_density(&self, u: f64) -> f64 {
        todo!("H1 {u}")
    }

    /// <u> = integral u f(u) du, closed form for the shifted Maxwellian, km/s.
    pub fn mean_speed(&self) -> f64 {
        todo!("H1")
    }

    /// The encounter (flux-weighted) speed law u f(u) / <u>, per km/s.
    pub fn flux_weighted_speed_density(&self, u: f64) -> f64 {
        todo!("H1 {u}")
    }

    /// xi(u) = u v_* / sigma^2, the Fisher concentration of the direction of u about -e_phi.
    pub fn concentration(&self, u: f64) -> f64 {
        todo!("H1 {u}")
    }

    /// integral f(u)/u du = erf(v_*/(sqrt2 sigma))/v_*, s/km (closed form).
    pub fn inverse_speed_moment(&self) -> f64 {
        todo!("H1")
    }

    /// V = integral lambda(xi(u)) f(u)/u du, s/km (numerical).
    pub fn velocity_integral(&self) -> f64 {
        todo!("H1")
    }
}

/// The Langevin function L(xi) = coth(xi) - 1/xi = <cos theta> of the Fisher law (series near 0).
pub fn langevin(xi: f64) -> f64 {
    todo!("H1 {xi}")
}

/// lambda(xi) = coth(xi)/xi - 1/xi^2 = L(xi)/xi = <b_phi^2 | u> / b^2 (eq. `eq:b_correction`);
/// 1/3 at xi -> 0 (series there, the closed form cancels), ~1/xi for large xi.
pub fn lambda(xi: f64) -> f64 {
    todo!("H1 {xi}")
}

/// Density of mu = cos(angle from the mean direction) under the von Mises-Fisher law on the
/// sphere with concentration xi: xi exp(xi mu) / (2 sinh xi), mu in [-1, 1] (1/2 at xi = 0).
pub fn fisher_cosine_density(mu: f64, xi: f64) -> f64 {
    todo!("H1 {mu}{xi}")
}
