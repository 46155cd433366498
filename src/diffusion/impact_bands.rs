//! Where D_II comes from: its share by impact parameter (docs/design.md 2.7).
//!
//! The same integrand as D_II, cut into bands of the star's impact parameter |b| (kpc):
//!
//! - fixed centre (the paper): D(b_lo <= |b| < b_hi) = 2 pi (r G/n_phi)^2 P(r) density_scale V
//!   integral dM dN/dM S M^2 [B(M; b_hi) - B(M; b_lo)], with B(M; b) = 2 integral_0^b b' h^2 db'
//!   the profile's impact integral cut at b (`SubhaloProfile::impact_integral`): closed form for
//!   Plummer, so the band D is as exact as D_II itself;
//! - tidal (star minus centre, `tidal.rs`): G(M, u_hat) = integral (F . e_phi)^2 d^2b restricted
//!   to the band, by the same split quadrature as `tidal::geometric_factor` (each half of the
//!   encounter plane in polar coordinates about its own impulse centre), with every ray clipped
//!   exactly to the band: about the star the band is an interval of rho; about the centre's
//!   impulse point -d it is where b_lo^2 <= rho^2 - 2 rho (d . e_psi) + |d|^2 < b_hi^2, at most two
//!   intervals from the roots of that quadratic. The bands are cut at |b| about the star, also in
//!   the centre's half, so they tile the disc |b| < b_max exactly (where `geometric_factor` cuts
//!   the centre's half at rho < b_max about the centre, an O((r/b_max)^3) difference).
//!
//! Shares are each band's D over the sum of the bands of the same kick model, so they add to 1.

use super::tidal::{COINCIDENT_CENTRES, INNER_DISC, TidalQuadrature, speed_weight};
use crate::math::gauss::{panel_nodes as nodes, weighted_sum as integrate};
use crate::resonance::Resonance;
use crate::subhalo::impulse::TidalPlane;
use crate::subhalo::{SubhaloPopulation, SubhaloProfile};
use crate::units::G;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// The fixed-centre D_II of each impact-parameter band [edges_i, edges_{i+1}) (kpc, increasing,
/// starting at 0 or above, ending at or below b_max), kpc^2 (km/s)^2 per internal time unit.
pub fn fixed_centre_by_band(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    edges: &[f64],
) -> Vec<f64> {
    let prefactor = super::diffusion_prefactor(resonance, population)
        * population.velocities.velocity_integral();
    let mf = &population.mass_function;
    let profile = &population.profile;
    edges
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0], w[1]);
            prefactor
                * mf.integrate(mf.mass_min, mf.mass_max, |m| {
                    let b_hi = profile.impact_integral(m, hi);
                    let b_lo = if lo > 0.0 {
                        profile.impact_integral(m, lo)
                    } else {
                        0.0
                    };
                    m * m * (b_hi - b_lo)
                })
        })
        .collect()
}

/// The sub-intervals of rho in [0, rho_cap) (at most two) where a point b = origin + rho e_psi
/// has lo <= |b| < hi, given p = origin . e_psi and o2 = |origin|^2: |b|^2 = rho^2 + 2 p rho + o2.
fn band_intervals(p: f64, o2: f64, lo: f64, hi: f64, rho_cap: f64) -> [(f64, f64); 2] {
    // {rho >= 0 : |b| < c} is one interval [a, z) (possibly empty): the roots of
    // rho^2 + 2 p rho + o2 - c^2 = 0 are -p -+ sqrt(p^2 - o2 + c^2).
    let inside = |c: f64| -> (f64, f64) {
        let disc = p * p - o2 + c * c;
        if disc <= 0.0 {
            return (0.0, 0.0);
        }
        let s = disc.sqrt();
        let (a, z) = ((-p - s).max(0.0), (-p + s).max(0.0));
        (a, z)
    };
    let (a_hi, z_hi) = inside(hi);
    let (a_lo, z_lo) = if lo > 0.0 { inside(lo) } else { (0.0, 0.0) };
    let clip = |(a, z): (f64, f64)| (a.min(rho_cap), z.min(rho_cap));
    if z_lo <= a_lo {
        // the inner disc is not met: the whole outer interval
        return [clip((a_hi, z_hi)), (0.0, 0.0)];
    }
    // the inner interval lies inside the outer one (|b| < lo implies |b| < hi)
    [clip((a_hi, a_lo)), clip((z_lo, z_hi))]
}

/// The band integrals of G(M, u_hat) = integral (F . e_phi)^2 d^2b over lo <= |b| < hi for each
/// band of `edges` (the tidal kick with `tidal`, the star's impulse alone otherwise).
pub fn geometric_factor_by_band(
    profile: &SubhaloProfile,
    edges: &[f64],
    mass: f64,
    u_hat: &Vector3<f64>,
    radius: f64,
    tidal: bool,
    q: &TidalQuadrature,
) -> Vec<f64> {
    let r_s = profile.scale_radius(mass);
    let plane = TidalPlane::new(profile, mass, u_hat, radius);
    let d = plane.centre_offset();
    let g_dot_e = |bx: f64, by: f64| plane.star(bx, by);
    let dn = (d.0 * d.0 + d.1 * d.1).sqrt();
    let f_sq = |bx: f64, by: f64| {
        if tidal {
            (g_dot_e(bx, by) - g_dot_e(bx + d.0, by + d.1)).powi(2)
        } else {
            g_dot_e(bx, by).powi(2)
        }
    };
    let bands = edges.len() - 1;
    if tidal && dn < COINCIDENT_CENTRES * r_s {
        return vec![0.0; bands]; // the two impulses coincide: no tidal kick
    }
    // (F . e)^2 ~ rho^2 / r_s^4 below r_s about either centre: rho < 1e-3 r_s adds ~1e-12 of G
    let rho_min = INNER_DISC * r_s;
    // integral over [a, z) of f(rho) rho d rho, Gauss-Legendre in ln rho
    let radial = |a: f64, z: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        let a = a.max(rho_min);
        if z <= a {
            return 0.0;
        }
        let (ta, tb) = (a.ln(), z.ln());
        let panels = ((tb - ta) / q.radial_efolds_per_panel).ceil().max(1.0) as usize;
        integrate(&nodes(q.nodes, panels, ta, tb), |t| {
            let rho = t.exp();
            f(rho) * rho * rho
        })
    };
    // One polar grid about `origin`, rays at angle psi + towards, clipped at the bisector
    // rho cos psi = |d|/2 when `split`.
    let half = |origin: (f64, f64), towards: f64, angles: &[(f64, f64)], split: bool| {
        let o2 = origin.0 * origin.0 + origin.1 * origin.1;
        let mut out = vec![0.0; bands];
        for &(psi, w) in angles {
            let (c, s) = ((psi + towards).cos(), (psi + towards).sin());
            let cap = if split && psi.cos() > 0.0 {
                0.5 * dn / psi.cos()
            } else {
                f64::INFINITY
            };
            let p = origin.0 * c + origin.1 * s;
            let along = |rho: f64| f_sq(origin.0 + rho * c, origin.1 + rho * s);
            for (i, band) in edges.windows(2).enumerate() {
                for (a, z) in band_intervals(p, o2, band[0], band[1], cap) {
                    out[i] += w * radial(a, z, &along);
                }
            }
        }
        out
    };
    if !tidal || dn < r_s {
        // star only, or both peaks within one scale radius (F smooth on the scale |d|): one
        // polar grid about the star
        let full_circle = nodes(q.nodes, 4 * q.angle_panels, 0.0, 2.0 * PI);
        return half((0.0, 0.0), 0.0, &full_circle, false);
    }
    let sides: Vec<(f64, f64)> = nodes(q.nodes, q.angle_panels, -0.5 * PI, 0.5 * PI)
        .into_iter()
        .chain(nodes(q.nodes, q.angle_panels, 0.5 * PI, 1.5 * PI))
        .collect();
    let about_star = half((0.0, 0.0), (-d.1).atan2(-d.0), &sides, true);
    let about_centre = half((-d.0, -d.1), d.1.atan2(d.0), &sides, true);
    about_star
        .iter()
        .zip(&about_centre)
        .map(|(a, b)| a + b)
        .collect()
}

/// The D_II of each impact-parameter band of `edges` (kpc) for the tidal kick (`tidal`) or the
/// star's impulse alone, by the outer quadrature of `tidal::diffusion_coefficient` (mass, mu,
/// alpha, with the speed weight W(mu)); kpc^2 (km/s)^2 per internal time unit.
pub fn diffusion_by_band(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    edges: &[f64],
    tidal: bool,
    q: &TidalQuadrature,
) -> Vec<f64> {
    let r = resonance.radius;
    let mf = &population.mass_function;
    let bands = edges.len() - 1;
    let decades = (mf.mass_max / mf.mass_min).log10();
    let mass_panels = ((decades * q.mass_panels_per_decade as f64).ceil() as usize).max(1);
    let mu_nodes = nodes(q.nodes, q.cosine_panels, -1.0, 1.0);
    let alpha_nodes = nodes(q.nodes, q.azimuth_panels, 0.0, PI);
    let weights: Vec<f64> = mu_nodes
        .iter()
        .map(|&(mu, _)| speed_weight(population, mu, 0.0))
        .collect();
    let per_mass = |mass: f64| -> Vec<f64> {
        let mut acc = vec![0.0; bands];
        for (&(mu, wmu), &w) in mu_nodes.iter().zip(&weights) {
            let s = (1.0 - mu * mu).max(0.0).sqrt();
            for &(alpha, wa) in &alpha_nodes {
                let u_hat = Vector3::new(s * alpha.cos(), -mu, s * alpha.sin());
                let g =
                    geometric_factor_by_band(&population.profile, edges, mass, &u_hat, r, tidal, q);
                for (a, gi) in acc.iter_mut().zip(g) {
                    *a += wmu * w * wa * gi / PI;
                }
            }
        }
        let scale = population.local_mass_density(r, mass) * mass * mass;
        acc.iter_mut().for_each(|a| *a *= scale);
        acc
    };
    let (ta, tb) = (mf.mass_min.ln(), mf.mass_max.ln());
    let mass_nodes = nodes(q.nodes, mass_panels, ta, tb);
    let values: Vec<Vec<f64>> = mass_nodes
        .par_iter()
        .map(|&(t, w)| {
            let m = t.exp();
            per_mass(m).into_iter().map(|v| w * v * m).collect()
        })
        .collect();
    let kick = r * G / resonance.order.n_phi as f64;
    (0..bands)
        .map(|i| 2.0 * kick * kick * values.iter().map(|v| v[i]).sum::<f64>())
        .collect()
}

/// One impact-parameter band's share of D_II(<mass_max) under both kick models.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct BandShare {
    pub b_lo_kpc: f64,
    pub b_hi_kpc: f64,
    pub share_fixed_centre: f64,
    pub share_tidal: f64,
}

/// The bands reported: [0, r_res], [r_res, 10], [10, 50], [50, b_max] kpc (an edge above b_max
/// or below the previous one is dropped, so the bands always tile [0, b_max]).
pub fn standard_edges(resonance_radius: f64, max_impact_parameter: f64) -> Vec<f64> {
    let mut edges = vec![0.0];
    for e in [resonance_radius, 10.0, 50.0] {
        if e > *edges.last().expect("non-empty") && e < max_impact_parameter {
            edges.push(e);
        }
    }
    edges.push(max_impact_parameter);
    edges
}

/// The share of D_II by impact-parameter band, fixed-centre (closed form) and tidal (quadrature
/// `q`), each normalised by its own model's total over the bands.
pub fn shares(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    edges: &[f64],
    q: &TidalQuadrature,
) -> Vec<BandShare> {
    let fixed = fixed_centre_by_band(resonance, population, edges);
    let tidal = diffusion_by_band(resonance, population, edges, true, q);
    let (sf, st): (f64, f64) = (fixed.iter().sum(), tidal.iter().sum());
    edges
        .windows(2)
        .zip(fixed.iter().zip(&tidal))
        .map(|(w, (f, t))| BandShare {
            b_lo_kpc: w[0],
            b_hi_kpc: w[1],
            share_fixed_centre: f / sf,
            share_tidal: t / st,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_intervals_about_the_origin_are_the_band() {
        let nonempty = |iv: [(f64, f64); 2]| -> Vec<(f64, f64)> {
            iv.into_iter().filter(|(a, z)| z > a).collect()
        };
        assert_eq!(
            nonempty(band_intervals(0.0, 0.0, 2.0, 5.0, f64::INFINITY)),
            vec![(2.0, 5.0)]
        );
        assert_eq!(
            nonempty(band_intervals(0.0, 0.0, 0.0, 5.0, f64::INFINITY)),
            vec![(0.0, 5.0)]
        );
        // clipped by the cap
        assert_eq!(
            nonempty(band_intervals(0.0, 0.0, 2.0, 5.0, 3.0)),
            vec![(2.0, 3.0)]
        );
    }

    #[test]
    fn band_intervals_off_centre_match_a_scan() {
        // origin at (3, 0); rays in several directions; compare with a fine scan of rho
        for &psi in &[0.0f64, 0.7, 1.6, 2.5, PI] {
            let (c, s) = (psi.cos(), psi.sin());
            let origin = (3.0, 0.0);
            let p = origin.0 * c + origin.1 * s;
            for &(lo, hi) in &[(0.0, 1.0), (1.0, 2.5), (2.5, 10.0), (0.5, 3.5)] {
                let iv = band_intervals(p, 9.0, lo, hi, 20.0);
                let total: f64 = iv.iter().map(|(a, z)| (z - a).max(0.0)).sum();
                let n = 200_000;
                let h = 20.0 / n as f64;
                let scanned = (0..n)
                    .filter(|&k| {
                        let rho = (k as f64 + 0.5) * h;
                        let b =
                            ((origin.0 + rho * c).powi(2) + (origin.1 + rho * s).powi(2)).sqrt();
                        b >= lo && b < hi
                    })
                    .count() as f64
                    * h;
                assert!(
                    (total - scanned).abs() < 4.0 * h,
                    "psi {psi} [{lo},{hi}): {total} vs {scanned}"
                );
            }
        }
    }
}
