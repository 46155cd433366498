//! The exact encounter sampler: steps 1-4 of the draw order of the module `encounter` and the
//! kick, every draw from its true law.

use super::{Encounter, EncounterSampler, decade_edges};
use crate::math::geometry::{perpendicular_basis, unit_disc_point};
use crate::resonance::Resonance;
use crate::subhalo::KickFrame;
use crate::subhalo::impulse::{centre_impact_vector, plummer_star_shape, plummer_tidal_shape};
use crate::subhalo::response::ResponseTable;
use crate::subhalo::samplers::{FluxSpeedSampler, MassSampler};
use crate::subhalo::velocity::{
    direction_with_cosine, fisher_cosine, fisher_gap_given_inverse, relative_velocity_direction,
};
use crate::subhalo::{SubhaloPopulation, SubhaloProfile};
use crate::units::G;
use nalgebra::Vector3;
use rand::Rng;

/// The exact encounter sampler: every draw from its true law (no histograms, no tables).
#[derive(Clone, Debug)]
pub struct ExactSampler {
    pub kick: KickFrame,
    mass: MassSampler,
    speed: FluxSpeedSampler,
    profile: SubhaloProfile,
    /// r_s^2 / M = (f_s r_8)^2 / 1e8 M_sun, kpc^2/M_sun, for the Plummer profile (its closed-form
    /// shape in `sample`); None for Hernquist.
    plummer_core_per_mass: Option<f64>,
    /// v_* / sigma^2, so that xi = u * this.
    concentration_per_speed: f64,
    /// sigma^2 / v_* (inf for v_* = 0), so that 1/xi = this / u.
    speed_per_concentration: f64,
    /// b_max, kpc
    max_impact_parameter: f64,
    /// r_res, kpc (also the distance to the Galactic centre)
    radius: f64,
    /// (r / n_phi) 2 G: Delta I = this * M / u * (shape . e_phi)
    kick_scale: f64,
    rate: f64,
    mass_edges: Vec<f64>,
    /// Only encounters with u >= this (km/s); 0 for the full process.
    speed_cut: f64,
    /// `[subhaloes] response = "calibrated"`: every kick scaled by sqrt(R(M, b, u)) of the
    /// measured response table in the kick model's frame (`diffusion::calibrated`), so that the
    /// process's D is the calibrated D_II; None: the impulse as it is.
    response: Option<std::sync::Arc<ResponseTable>>,
}

impl ExactSampler {
    /// The encounter process of `population` seen by a star at `resonance.radius`.
    pub fn new(resonance: &Resonance, population: &SubhaloPopulation, kick: KickFrame) -> Self {
        let v = &population.velocities;
        let mf = &population.mass_function;
        Self {
            kick,
            mass: MassSampler::new(mf),
            speed: FluxSpeedSampler::new(v.star_speed, v.sigma),
            profile: population.profile,
            plummer_core_per_mass: population.profile.plummer_core_per_mass(),
            concentration_per_speed: v.star_speed / (v.sigma * v.sigma),
            speed_per_concentration: v.sigma * v.sigma / v.star_speed,
            max_impact_parameter: population.max_impact_parameter,
            radius: resonance.radius,
            kick_scale: resonance.radius / resonance.order.n_phi as f64 * 2.0 * G,
            rate: population.encounter_rate(resonance.radius),
            mass_edges: decade_edges(mf.mass_min, mf.mass_max),
            speed_cut: 0.0,
            response: None,
        }
    }

    /// The same process with every kick scaled by sqrt(R(M, b, u)) from `table`, in the
    /// sampler's own kick frame. No extra draws: the draw order is unchanged.
    pub fn with_response(mut self, table: ResponseTable) -> Self {
        self.response = Some(std::sync::Arc::new(table));
        self
    }

    /// (r / n_phi) 2 G, kpc (km/s)^2 / M_sun: |Delta I| = this x M / u x |h(b) b_hat . e_phi|.
    pub fn kick_scale(&self) -> f64 {
        self.kick_scale
    }

    /// The same process restricted to encounters with u >= `u_min` (km/s): the rate is
    /// multiplied by P(u >= u_min) of the flux-weighted law and u is drawn from that law
    /// truncated (rejection from the full law: exact). Used to compare with an analytic D under
    /// the same cut, which removes the heavy 1/u tail of the kick distribution (docs/design.md 2.5).
    pub fn with_speed_cut(mut self, population: &SubhaloPopulation, u_min: f64) -> Self {
        let kept = 1.0 - population.velocities.flux_weighted_speed_cdf(u_min);
        self.rate *= kept;
        self.speed_cut = u_min;
        self
    }
}

impl EncounterSampler for ExactSampler {
    fn rate(&self) -> f64 {
        self.rate
    }

    fn mass_bin_edges(&self) -> &[f64] {
        &self.mass_edges
    }

    /// Steps 1-4 of the module's draw order, with the Fisher cosine as 1 - `fisher_gap` (no
    /// transcendental function) and, for the Plummer profile, the shapes in closed form without
    /// a square root: fixed centre h(b) p_x/rho = b_max p_x / (b_max^2 rho^2 + r_s^2), r_s^2 = c M;
    /// tidal b_y/(b^2 + r_s^2) - c_y/(|c_perp|^2 + r_s^2) over one common denominator.
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        let mass = self.mass.sample_by_exponential(rng);
        let mut u = self.speed.sample(rng);
        while u < self.speed_cut {
            u = self.speed.sample(rng);
        }
        let inverse_u = 1.0 / u;
        let y = fisher_gap_given_inverse(
            rng,
            u * self.concentration_per_speed,
            inverse_u * self.speed_per_concentration,
        );
        let b_max = self.max_impact_parameter;
        let (b, shape_phi) = match self.kick {
            KickFrame::FixedCentre => {
                // as in `kick_on_disc`: b_vec . e_phi = b_max p_x sqrt(1 - mu^2), and
                // 1 - mu^2 = y (2 - y) without cancellation near mu = 1
                let e_perp = (y * (2.0 - y)).sqrt();
                let (px, _, rho2) = unit_disc_point(rng);
                let b = b_max * rho2.sqrt();
                let shape = match self.plummer_core_per_mass {
                    Some(c) => plummer_star_shape(b_max, px, rho2, c * mass),
                    None => {
                        let r_s = self.profile.scale_radius(mass);
                        self.profile.impulse_shape(b, r_s) * px / rho2.sqrt()
                    }
                };
                (b, shape * e_perp)
            }
            KickFrame::GalacticCentre => {
                let mu = 1.0 - y;
                let u_hat = direction_with_cosine(rng, mu);
                match self.plummer_core_per_mass {
                    // Plummer: h(rho)/rho = 1/(rho^2 + r_s^2), so the star's and the centre's
                    // e_phi components need neither |b_c| nor a division by a length
                    Some(c) => {
                        let (e1, e2) = perpendicular_basis(&u_hat);
                        let (px, py, rho2) = unit_disc_point(rng);
                        let b_vec = (e1 * px + e2 * py) * b_max;
                        let mut cv = b_vec;
                        cv.x += self.radius;
                        let c_perp = centre_impact_vector(&cv, &u_hat);
                        (
                            b_max * rho2.sqrt(),
                            plummer_tidal_shape(b_vec.y, &c_perp, b_max, rho2, c * mass),
                        )
                    }
                    None => self.tidal_shape(rng, &u_hat, self.profile.scale_radius(mass), b_max),
                }
            }
        };
        let scale = self.response_scale(mass, b, u);
        Encounter {
            mass,
            impact_parameter: b,
            speed: u,
            delta_i: self.kick_scale * mass * inverse_u * shape_phi * scale,
        }
    }
}

impl ExactSampler {
    /// Steps 3-4 of the draw order and the kick, for given M (M_sun) and u (km/s): the direction
    /// of u, the impact point uniform on the disc of radius `b_max` (kpc) perpendicular to u,
    /// and Delta I. The exact sampler calls it with the population's b_max; the hybrid sampler
    /// (`montecarlo::hybrid`) with b*(M, u), so that both compute a kick by the same code.
    #[inline]
    pub fn kick_on_disc<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        mass: f64,
        u: f64,
        b_max: f64,
    ) -> Encounter {
        let xi = u * self.concentration_per_speed;
        let r_s = self.profile.scale_radius(mass);
        // Delta v = (2 G M / u) h(b) b_hat; only the e_phi (y) component matters.
        let (b, shape_phi) = match self.kick {
            KickFrame::FixedCentre => {
                // Only mu matters: in the encounter plane, take the first axis along the
                // projection of e_phi (length sqrt(1 - mu^2)); the impact point is isotropic in
                // the plane, so b_vec . e_phi = b_max p_x sqrt(1 - mu^2) exactly, and the
                // azimuth of u_hat about e_phi need not be drawn.
                let mu = fisher_cosine(rng, xi);
                let (px, _, rho2) = unit_disc_point(rng);
                let rho = rho2.sqrt();
                let b = b_max * rho;
                let e_perp = (1.0 - mu * mu).max(0.0).sqrt();
                (b, self.profile.impulse_shape(b, r_s) * px / rho * e_perp)
            }
            KickFrame::GalacticCentre => {
                let u_hat = relative_velocity_direction(rng, xi);
                self.tidal_shape(rng, &u_hat, r_s, b_max)
            }
        };
        self.encounter(mass, b, u, shape_phi)
    }

    /// Step 4 for the tidal kick given the direction `u_hat`: the impact point (one uniform disc
    /// point) on the disc of radius `b_max` perpendicular to u, and (|b|, the e_phi component of
    /// h(b) b_hat minus that of the Galactic centre's impulse from the same straight line).
    #[inline]
    fn tidal_shape<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        u_hat: &Vector3<f64>,
        r_s: f64,
        b_max: f64,
    ) -> (f64, f64) {
        let (e1, e2) = perpendicular_basis(u_hat);
        let (px, py, rho2) = unit_disc_point(rng);
        let b_vec = (e1 * px + e2 * py) * b_max;
        let b = b_max * rho2.sqrt();
        // The centre sits at -r e_R: the subhalo passes it at b_vec + r e_R + u t, whose
        // perpendicular part is the centre's impact vector.
        let mut c = b_vec;
        c.x += self.radius;
        let c_perp = centre_impact_vector(&c, u_hat);
        (
            b,
            self.profile.kind.tidal_shape_phi(r_s, &b_vec, b, &c_perp),
        )
    }

    /// sqrt(R(M, b, u)) of the response table, 1 without one.
    #[inline]
    fn response_scale(&self, mass: f64, b: f64, u: f64) -> f64 {
        self.response
            .as_ref()
            .map_or(1.0, |r| r.response(self.kick, mass, b, u).max(0.0).sqrt())
    }

    /// The encounter with Delta I = K M/u x `shape_phi` (x sqrt(R) with a response table).
    #[inline]
    fn encounter(&self, mass: f64, b: f64, u: f64, shape_phi: f64) -> Encounter {
        let scale = self.response_scale(mass, b, u);
        Encounter {
            mass,
            impact_parameter: b,
            speed: u,
            delta_i: self.kick_scale * mass / u * shape_phi * scale,
        }
    }
}
