//! The quadratures of the weak set: per mass decade its D, fourth moment and strong rate
//! (module docs of `hybrid`).

use super::boundary::WeakBoundary;
use super::tails::{TailTable, fourth_direction_factor, speed_grid};
use super::tidal_geometry::TidalGeometry;
use super::{gl_nodes, log_nodes, split_log_nodes};
use crate::diffusion;
use crate::diffusion::calibrated::calibrated_diffusion_coefficient;
use crate::resonance::Resonance;
use crate::subhalo::KickFrame;
use crate::subhalo::SubhaloPopulation;
use crate::subhalo::response::ResponseTable;
use crate::subhalo::velocity::{fisher_cosine_density, lambda};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// The moments of one decade's weak (and whole) process, internal units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct DecadeMoments {
    pub(super) d_weak: f64,
    pub(super) d_total: f64,
    /// integral Delta I^4 dGamma_weak, (kpc km/s)^4 per internal time unit.
    pub(super) fourth: f64,
    pub(super) strong_rate: f64,
}

/// The quadratures of the weak set (module docs).
pub(super) struct WeakQuadrature<'a> {
    resonance: &'a Resonance,
    population: &'a SubhaloPopulation,
    boundary: &'a WeakBoundary,
    /// fixed centre: V (lambda f/u) and V4 ((3/8)<(1-mu^2)^2> f/u^3)
    v2: TailTable,
    v4: TailTable,
    /// tidal: per mu node, W (f/u p) and W4 (f/u^3 p)
    mu_nodes: Vec<(f64, f64)>,
    w2: Vec<TailTable>,
    w4: Vec<TailTable>,
    /// fixed centre with a response table (module docs, "Calibrated response")
    calibrated: Option<CalibratedTails<'a>>,
}

/// The u-tails of the calibrated fixed-centre quadrature: R(M, b, u) = sum_k phi_k(u) R_k(M, b),
/// so the u-integral of lambda f/u R above u_min is sum_k R_k V_k(u_min) and that of
/// (3/8)<(1-mu^2)^2> f/u^3 R^2 is sum_kl R_k R_l V4_kl(u_min) (phi_k phi_l = 0 for |k - l| > 1).
struct CalibratedTails<'a> {
    table: &'a ResponseTable,
    /// V_k: lambda f/u phi_k
    v2: Vec<TailTable>,
    /// V4_kk and V4_k,k+1: (3/8)<(1-mu^2)^2> f/u^3 phi_k phi_l
    v4_diagonal: Vec<TailTable>,
    v4_adjacent: Vec<TailTable>,
}

impl<'a> WeakQuadrature<'a> {
    pub(super) fn new(
        resonance: &'a Resonance,
        population: &'a SubhaloPopulation,
        boundary: &'a WeakBoundary,
        response: Option<&'a ResponseTable>,
    ) -> Self {
        let v = population.velocities;
        let mut grid = speed_grid(v.speed_cut());
        if let Some(table) = response {
            // the hats' kinks on grid points, so that every tail panel is smooth
            let (first, top) = (grid[0], v.speed_cut());
            grid.extend(
                table
                    .speeds_km_s
                    .iter()
                    .copied()
                    .filter(|&u| u > first && u < top),
            );
            grid.sort_by(f64::total_cmp);
            grid.dedup();
        }
        let f_over_u = move |u: f64| if u > 0.0 { v.speed_density(u) / u } else { 0.0 };
        let (v2, v4, mu_nodes, w2, w4) = match boundary.kick {
            KickFrame::FixedCentre => (
                TailTable::new(&grid, &|u| lambda(v.concentration(u)) * f_over_u(u)),
                TailTable::new(&grid, &|u| {
                    fourth_direction_factor(v.concentration(u)) * f_over_u(u) / (u * u)
                }),
                Vec::new(),
                Vec::new(),
                Vec::new(),
            ),
            KickFrame::GalacticCentre => {
                let mu_nodes = gl_nodes(8, 2, -1.0, 1.0);
                let w2 = mu_nodes
                    .par_iter()
                    .map(|&(mu, _)| {
                        TailTable::new(&grid, &|u| {
                            f_over_u(u) * fisher_cosine_density(mu, v.concentration(u))
                        })
                    })
                    .collect();
                let w4 = mu_nodes
                    .par_iter()
                    .map(|&(mu, _)| {
                        TailTable::new(&grid, &|u| {
                            f_over_u(u) / (u * u) * fisher_cosine_density(mu, v.concentration(u))
                        })
                    })
                    .collect();
                let empty = TailTable {
                    grid: vec![0.0],
                    tail: vec![0.0],
                };
                (empty.clone(), empty, mu_nodes, w2, w4)
            }
        };
        let calibrated = response.map(|table| {
            let n = table.speeds_km_s.len();
            let hat = move |k: usize, u: f64| table.speed_hat(k, u);
            let v2 = (0..n)
                .into_par_iter()
                .map(|k| {
                    TailTable::new(&grid, &|u| {
                        hat(k, u) * lambda(v.concentration(u)) * f_over_u(u)
                    })
                })
                .collect();
            let fourth = move |k: usize, l: usize, u: f64| {
                hat(k, u) * hat(l, u) * fourth_direction_factor(v.concentration(u)) * f_over_u(u)
                    / (u * u)
            };
            let v4_diagonal = (0..n)
                .into_par_iter()
                .map(|k| TailTable::new(&grid, &|u| fourth(k, k, u)))
                .collect();
            let v4_adjacent = (0..n.saturating_sub(1))
                .into_par_iter()
                .map(|k| TailTable::new(&grid, &|u| fourth(k, k + 1, u)))
                .collect();
            CalibratedTails {
                table,
                v2,
                v4_diagonal,
                v4_adjacent,
            }
        });
        Self {
            resonance,
            population,
            boundary,
            v2,
            v4,
            mu_nodes,
            w2,
            w4,
            calibrated,
        }
    }

    /// sum_k R_k V_k(u_min) and sum_kl R_k R_l V4_kl(u_min) for the responses `r` at the speed
    /// nodes (calibrated fixed centre).
    fn calibrated_tails(&self, r: &[f64], u_min: f64) -> (f64, f64) {
        let c = self.calibrated.as_ref().expect("a response table");
        let v = self.population.velocities;
        let f_over_u = |u: f64| if u > 0.0 { v.speed_density(u) / u } else { 0.0 };
        let hat = |k: usize, u: f64| c.table.speed_hat(k, u);
        let fourth = |k: usize, l: usize, u: f64| {
            hat(k, u) * hat(l, u) * fourth_direction_factor(v.concentration(u)) * f_over_u(u)
                / (u * u)
        };
        let mut d = 0.0;
        let mut f4 = 0.0;
        for (k, &rk) in r.iter().enumerate() {
            d += rk
                * c.v2[k].above(u_min, &|u| {
                    hat(k, u) * lambda(v.concentration(u)) * f_over_u(u)
                });
            f4 += rk * rk * c.v4_diagonal[k].above(u_min, &|u| fourth(k, k, u));
            if k + 1 < r.len() {
                f4 += 2.0 * rk * r[k + 1] * c.v4_adjacent[k].above(u_min, &|u| fourth(k, k + 1, u));
            }
        }
        (d, f4)
    }

    fn v2_above(&self, u_min: f64) -> f64 {
        let v = self.population.velocities;
        self.v2.above(u_min, &|u| {
            lambda(v.concentration(u)) * v.speed_density(u) / u
        })
    }

    fn v4_above(&self, u_min: f64) -> f64 {
        let v = self.population.velocities;
        self.v4.above(u_min, &|u| {
            fourth_direction_factor(v.concentration(u)) * v.speed_density(u) / (u * u * u)
        })
    }

    fn w_above(&self, i: usize, u_min: f64, power: i32) -> f64 {
        let v = self.population.velocities;
        let mu = self.mu_nodes[i].0;
        let f = |u: f64| {
            v.speed_density(u) / u.powi(power - 1) * fisher_cosine_density(mu, v.concentration(u))
        };
        match power {
            2 => self.w2[i].above(u_min, &f),
            _ => self.w4[i].above(u_min, &f),
        }
    }

    /// The moments of the decade [lo, hi]: 8-point Gauss-Legendre, 2 panels per decade in ln M,
    /// mass nodes in parallel, summed in node order.
    pub(super) fn decade(&self, lo: f64, hi: f64) -> DecadeMoments {
        let mf = &self.population.mass_function;
        let nodes = match &self.calibrated {
            None => {
                let panels = ((hi / lo).log10() * 2.0).ceil().max(1.0) as usize;
                gl_nodes(8, panels, lo.ln(), hi.ln())
            }
            Some(c) => {
                // split at the table's mass nodes (kinks of R, jumps of E) inside the decade
                let mut edges = vec![lo];
                edges.extend(
                    c.table
                        .masses_msun
                        .iter()
                        .copied()
                        .filter(|&m| m > lo && m < hi),
                );
                edges.push(hi);
                edges
                    .windows(2)
                    .flat_map(|w| {
                        let panels = ((w[1] / w[0]).log10() * 2.0).ceil().max(1.0) as usize;
                        gl_nodes(8, panels, w[0].ln(), w[1].ln())
                    })
                    .collect()
            }
        };
        let values: Vec<DecadeMoments> = nodes
            .par_iter()
            .map(|&(t, w)| {
                let m = t.exp();
                let scale = w * m * mf.density(m);
                let p = self.per_mass(m);
                DecadeMoments {
                    d_weak: scale * p.d_weak,
                    d_total: scale * p.d_total,
                    fourth: scale * p.fourth,
                    strong_rate: scale * p.strong_rate,
                }
            })
            .collect();
        let mut out = DecadeMoments::default();
        for v in values {
            out.d_weak += v.d_weak;
            out.d_total += v.d_total;
            out.fourth += v.fourth;
            out.strong_rate += v.strong_rate;
        }
        let local =
            self.population.radial.density(self.resonance.radius) * self.population.density_scale;
        let k = self.boundary.kick_scale;
        // D_II's prefactor 2 pi (r G/n_phi)^2 P(r) density_scale; the tidal sums integrate over
        // the encounter plane d^2b, which holds the pi that the fixed-centre B leaves outside.
        let prefactor = diffusion::diffusion_prefactor(self.resonance, self.population);
        let tidal_prefactor = prefactor / PI;
        if let Some(c) = &self.calibrated {
            // the calibrated decade D (`diffusion::calibrated`, its own quadrature)
            let mut decade = *self.population;
            decade.mass_function.mass_min = lo;
            decade.mass_function.mass_max = hi;
            out.d_total = calibrated_diffusion_coefficient(
                self.resonance,
                &decade,
                c.table,
                KickFrame::FixedCentre,
            );
        } else if self.boundary.kick == KickFrame::FixedCentre {
            // the closed-form decade D (eq. `eq:diffusion` restricted to the decade)
            out.d_total =
                diffusion::diffusion_coefficient_between(self.resonance, self.population, lo, hi);
        } else {
            out.d_total *= tidal_prefactor;
        }
        out.d_weak *= match self.boundary.kick {
            KickFrame::FixedCentre => prefactor,
            KickFrame::GalacticCentre => tidal_prefactor,
        };
        out.fourth *= k.powi(4) * local;
        out.strong_rate *= local * self.population.velocities.mean_speed();
        out
    }

    /// The strong rate per unit n(M) dM over P s <u>: pi B0^2 CDF(u0) + integral 2 pi rho
    /// CDF(u*(M, rho)) drho on the rho nodes `outer` of [B0, b_max].
    fn strong_per_mass(&self, mass: f64, b0: f64, u0: f64, outer: &[(f64, f64)]) -> f64 {
        let v = self.population.velocities;
        let cdf = |u: f64| v.flux_weighted_speed_cdf(u);
        let mut strong = PI * b0 * b0 * cdf(u0);
        for &(rho, w) in outer {
            strong += w * 2.0 * PI * rho * cdf(self.boundary.weak_speed(mass, rho));
        }
        strong
    }

    /// Per unit n(M) dM: D parts (without prefactors), the fourth moment and the strong rate.
    fn per_mass(&self, mass: f64) -> DecadeMoments {
        let b = self.boundary;
        let b_max = b.max_impact_parameter;
        let r_s = self.population.profile.scale_radius(mass);
        let b0 = b.inner_radius(mass).min(b_max);
        let u0 = b.all_weak_speed(mass);
        if self.calibrated.is_some() {
            return self.per_mass_calibrated(mass, r_s, b0, u0);
        }
        let outer = log_nodes(8, 0.5, b0, b_max);
        let strong = self.strong_per_mass(mass, b0, u0, &outer);
        let profile = &self.population.profile;
        match b.kick {
            KickFrame::FixedCentre => {
                let inner2 = profile.impact_integral(mass, b0);
                let inner4 = log_nodes(8, 1.0, 1e-6 * r_s, b0)
                    .iter()
                    .map(|&(rho, w)| w * 2.0 * PI * rho * profile.impulse_shape(rho, r_s).powi(4))
                    .sum::<f64>();
                let mut d = self.v2_above(u0) * inner2;
                let mut f4 = self.v4_above(u0) * inner4;
                for &(rho, w) in &outer {
                    let h = profile.impulse_shape(rho, r_s);
                    let us = b.weak_speed(mass, rho);
                    d += w * 2.0 * rho * h * h * self.v2_above(us);
                    f4 += w * 2.0 * PI * rho * h.powi(4) * self.v4_above(us);
                }
                DecadeMoments {
                    d_weak: mass * mass * d,
                    d_total: 0.0,
                    fourth: mass.powi(4) * f4,
                    strong_rate: strong,
                }
            }
            KickFrame::GalacticCentre => {
                let alpha_nodes = gl_nodes(8, 1, 0.0, PI);
                let radius = self.resonance.radius;
                let speeds: Vec<f64> = outer
                    .iter()
                    .map(|&(rho, _)| b.weak_speed(mass, rho))
                    .collect();
                let (mut d, mut dt, mut f4) = (0.0, 0.0, 0.0);
                for (i, &(mu, wmu)) in self.mu_nodes.iter().enumerate() {
                    let s = (1.0 - mu * mu).max(0.0).sqrt();
                    let w2_0 = self.w_above(i, u0, 2);
                    let w4_0 = self.w_above(i, u0, 4);
                    let w2_full = self.w_above(i, 0.0, 2);
                    let w2_out: Vec<f64> = speeds.iter().map(|&u| self.w_above(i, u, 2)).collect();
                    let w4_out: Vec<f64> = speeds.iter().map(|&u| self.w_above(i, u, 4)).collect();
                    for &(alpha, wa) in &alpha_nodes {
                        let u_hat = Vector3::new(s * alpha.cos(), -mu, s * alpha.sin());
                        let geo = TidalGeometry::new(profile, mass, &u_hat, radius);
                        let (g2, g4) = geo.disc_moments(b_max);
                        let (mut a2, mut a4) = (0.0, 0.0);
                        let (mut o2, mut o4) = (0.0, 0.0);
                        for (k, &(rho, w)) in outer.iter().enumerate() {
                            let (p2, p4) = geo.ring_moments(rho);
                            a2 += w * rho * p2;
                            a4 += w * rho * p4;
                            o2 += w * rho * p2 * w2_out[k];
                            o4 += w * rho * p4 * w4_out[k];
                        }
                        let weight = wmu * wa / PI;
                        d += weight * (w2_0 * (g2 - a2) + o2);
                        f4 += weight * (w4_0 * (g4 - a4) + o4);
                        dt += weight * w2_full * g2;
                    }
                }
                DecadeMoments {
                    d_weak: mass * mass * d,
                    d_total: mass * mass * dt,
                    fourth: mass.powi(4) * f4,
                    strong_rate: strong,
                }
            }
        }
    }
}

impl WeakQuadrature<'_> {
    /// [`WeakQuadrature::per_mass`] for fixed-centre kicks scaled by sqrt(R) (module docs,
    /// "Calibrated response"): the same (M, rho) order, R held at the table's smallest b below it
    /// (the closed-form B there), the rho panels split at the table's b nodes. r_s, B0 (capped at
    /// b_max) and u0 of `mass` as [`WeakQuadrature::per_mass`] has them.
    fn per_mass_calibrated(&self, mass: f64, r_s: f64, b0: f64, u0: f64) -> DecadeMoments {
        let c = self.calibrated.as_ref().expect("a response table");
        let table = c.table;
        let nodes = &table.impact_parameters_kpc;
        let b_min = nodes[0];
        let b = self.boundary;
        let b_max = b.max_impact_parameter;
        let outer = split_log_nodes(8, 0.5, b0, b_max, nodes);
        let strong = self.strong_per_mass(mass, b0, u0, &outer);
        let profile = &self.population.profile;
        let responses = |rho: f64| table.speed_node_responses(KickFrame::FixedCentre, mass, rho);
        // inner disc rho < B0, weak for u > u0: below b_min the speed nodes' R held at b_min
        // (with the closed-form B), the hats above
        let split = b0.min(b_min);
        let (h2, h4) = self.calibrated_tails(&responses(split), u0);
        let mut d = h2 * profile.impact_integral(mass, split);
        let inner4 = log_nodes(8, 1.0, 1e-6 * r_s, split)
            .iter()
            .map(|&(rho, w)| w * 2.0 * PI * rho * profile.impulse_shape(rho, r_s).powi(4))
            .sum::<f64>();
        let mut f4 = h4 * inner4;
        for &(rho, w) in &split_log_nodes(8, 0.5, split, b0, nodes) {
            let h = profile.impulse_shape(rho, r_s);
            let (t2, t4) = self.calibrated_tails(&responses(rho), u0);
            d += w * 2.0 * rho * h * h * t2;
            f4 += w * 2.0 * PI * rho * h.powi(4) * t4;
        }
        // the annulus B0 < rho < b_max, weak for u > u*(M, rho)
        for &(rho, w) in &outer {
            let h = profile.impulse_shape(rho, r_s);
            let us = b.weak_speed(mass, rho);
            let (t2, t4) = self.calibrated_tails(&responses(rho), us);
            d += w * 2.0 * rho * h * h * t2;
            f4 += w * 2.0 * PI * rho * h.powi(4) * t4;
        }
        DecadeMoments {
            d_weak: mass * mass * d,
            d_total: 0.0,
            fourth: mass.powi(4) * f4,
            strong_rate: strong,
        }
    }
}
