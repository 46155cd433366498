//! D_II with the impulse calibrated from orbits (docs/design.md 2.7).
//!
//! `erasure kick-response` measures, per (M, b, u) cell and kick frame, the response
//! R = sum(Delta I_sim^2) / sum(Delta I_impulse^2) over Fisher directions, impact azimuths and
//! slow angles (`orbit::kick_response`). Since D_II = (1/2) integral dGamma <Delta I^2>, an
//! encounter whose real kick has R times the impulse's mean square contributes R times as much:
//!
//! ```text
//! D_cal = 2 pi (r G/n_phi)^2 P(r) density_scale integral dM dN/dM S M^2
//!         integral du lambda(xi(u)) f(u)/u integral_0^b_max 2 b h(b; M)^2 R(M, b, u) db     (fixed centre)
//! ```
//!
//! the integrand of eq. `eq:diffusion` with R inside (R = 1 gives the paper's D_II exactly).
//! R(M, b, u) is interpolated as `subhalo::response` says: linearly in R over (ln M, ln b) and u,
//! (u/u_0)^p below the lowest speed node, held at the other edges (below the smallest b too:
//! the subhalo's core makes R there far from 1, `subhalo::response` says why).
//!
//! Numerics (fixed centre): the speed integral of each speed node's hat function,
//! W_k = integral lambda f/u phi_k(u) du, on the panel rule of `RelativeVelocityLaw::
//! velocity_integral` (so sum_k W_k = V to ~1e-15); the b integral from the table's smallest b
//! to b_max by 20-point Gauss-Legendre in ln b on each interval between b nodes, below it the
//! closed-form B(M; b_min) times the smallest b's speed-weighted R; the mass integral by
//! `MassFunction::integrate`.
//!
//! Galactic-centre frame: a table with R'_GC (the Galactic-centre kick's mean square per
//! fixed-centre impulse, `orbit::kick_table`) is folded exactly as above with R'_GC in place of
//! R. A table without R'_GC (approximate): the tidal integrand does
//! not factor into b and u, so D_cal is
//! sum over (mass band, b band) of D_tidal(band) R_band, with D_tidal(band) from
//! `diffusion::impact_bands::diffusion_by_band` (standard quadrature) and R_band the response
//! at that band's (M, b) node averaged over u with the fixed-centre speed weight lambda f/u.
//! Bands: masses split at the geometric midpoints between mass nodes, b at the geometric
//! midpoints between b nodes, [0, b_min] at the smallest b's R. This treats R as piecewise constant in M
//! and b and ignores the coupling of the tidal kick's direction dependence with u, so it is
//! good to the spread of R over a band, not to the table's error.

use super::impact_bands::diffusion_by_band;
use super::tidal::TidalQuadrature;
use crate::math::quad::gauss_legendre;
use crate::resonance::Resonance;
use crate::subhalo::response::ResponseTable;
use crate::subhalo::velocity::lambda;
use crate::subhalo::{KickFrame, SubhaloPopulation};

/// W_k = integral lambda(xi(u)) f(u)/u phi_k(u) du, s/km: the speed weight of each speed node's
/// hat function phi_k (`ResponseTable::speed_hat`), on the panel rule of
/// `velocity_integral` (20 nodes per sigma/2 over [0, v_* + 14 sigma]).
fn speed_node_weights(population: &SubhaloPopulation, table: &ResponseTable) -> Vec<f64> {
    let v = &population.velocities;
    let hi = v.speed_cut();
    let panels = (hi / (0.5 * v.sigma)).ceil() as usize;
    (0..table.speeds_km_s.len())
        .map(|k| {
            gauss_legendre(
                |u| {
                    let hat = table.speed_hat(k, u);
                    if hat == 0.0 || u <= 0.0 {
                        return 0.0;
                    }
                    hat * lambda(v.concentration(u)) * v.speed_density(u) / u
                },
                0.0,
                hi,
                panels,
            )
        })
        .collect()
}

/// The D_II of `population` at `resonance` with every encounter's mean-square kick scaled by
/// the table's R(M, b, u) in `frame` (inertial: the paper's fixed-centre kick; Galactic centre:
/// the tidal kick), kpc^2 (km/s)^2 per internal time unit (module docs; the tidal frame is
/// approximate there).
pub fn calibrated_diffusion_coefficient(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    frame: KickFrame,
) -> f64 {
    match frame {
        KickFrame::FixedCentre => fixed_centre(resonance, population, table, &|m, b, out| {
            table.at_speed_nodes(KickFrame::FixedCentre, m, b, out)
        }),
        // R'_GC per fixed-centre impulse folds like the fixed-centre R (module docs); a table
        // without it is folded by bands against the tidal D
        KickFrame::GalacticCentre if table.has_per_fixed_impulse() => {
            fixed_centre(resonance, population, table, &|m, b, out| {
                table.per_fixed_impulse_at_speed_nodes(m, b, out)
            })
        }
        KickFrame::GalacticCentre => tidal(resonance, population, table),
    }
}

/// The calibrated D_II's uncertainty from the table's errors: `replicas` copies of the table
/// with every cell's R drawn independently from N(R, sigma_R) (clipped at 0), from
/// `rng::auxiliary_stream(seed, 0x6361_6c69)` in row-major cell order, inertial, then
/// Galactic-centre values, then R'_GC if the table has it; returns (mean, standard deviation) of their D_II. Independent cells
/// is an assumption (neighbouring cells share no draws), so this is the statistical error
/// only, not the interpolation's.
pub fn calibrated_diffusion_spread(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    frame: KickFrame,
    replicas: usize,
    seed: u64,
) -> (f64, f64) {
    use rand_distr::{Distribution, StandardNormal};
    use rayon::prelude::*;
    let mut rng = crate::rng::auxiliary_stream(seed, 0x6361_6c69);
    // drawn in order, then folded in parallel: the same values whatever the thread count
    let tables: Vec<ResponseTable> = (0..replicas.max(2))
        .map(|_| {
            let mut t = table.clone();
            for (r, e) in t
                .response_inertial
                .iter_mut()
                .zip(&table.response_inertial_error)
                .chain(
                    t.response_galactic_centre
                        .iter_mut()
                        .zip(&table.response_galactic_centre_error),
                )
                .chain(
                    t.response_galactic_centre_per_fixed_impulse
                        .iter_mut()
                        .zip(&table.response_galactic_centre_per_fixed_impulse_error),
                )
            {
                let z: f64 = StandardNormal.sample(&mut rng);
                *r = (*r + e * z).max(0.0);
            }
            t
        })
        .collect();
    let values: Vec<f64> = tables
        .par_iter()
        .map(|t| calibrated_diffusion_coefficient(resonance, population, t, frame))
        .collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// The fixed-centre impulse D_II's integral with the node values `node(M, b, out)` inside (held
/// at the table's smallest b below it).
fn fixed_centre(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    node: &dyn Fn(f64, f64, &mut [f64]),
) -> f64 {
    let prefactor = super::diffusion_prefactor(resonance, population);
    let weights = speed_node_weights(population, table);
    let b_max = population.max_impact_parameter;
    let b_min = table.impact_parameters_kpc[0];
    // ln b panels: the table's b intervals clipped to [b_min, b_max], and [b_last, b_max].
    let mut edges: Vec<f64> = table
        .impact_parameters_kpc
        .iter()
        .copied()
        .filter(|&b| b < b_max)
        .collect();
    edges.push(b_max);
    let profile = &population.profile;
    let mf = &population.mass_function;
    prefactor
        * mf.integrate(mf.mass_min, mf.mass_max, |m| {
            let r_s = profile.scale_radius(m);
            // below the smallest b the node values are those at it: the closed-form B there
            let mut held = vec![0.0; weights.len()];
            node(m, b_min.min(b_max), &mut held);
            let held: f64 = weights.iter().zip(&held).map(|(w, r)| w * r).sum();
            let inner = held * profile.impact_integral(m, b_min.min(b_max));
            let outer: f64 = edges
                .windows(2)
                .map(|w| {
                    gauss_legendre(
                        |t| {
                            let b = t.exp();
                            let h = profile.impulse_shape(b, r_s);
                            let mut nodes = vec![0.0; weights.len()];
                            node(m, b, &mut nodes);
                            let ru: f64 = weights.iter().zip(&nodes).map(|(w, r)| w * r).sum();
                            2.0 * b * b * h * h * ru
                        },
                        w[0].ln(),
                        w[1].ln(),
                        1,
                    )
                })
                .sum();
            m * m * (inner + outer)
        })
}

/// Geometric midpoints between nodes, with `lo` and `hi` as the outer edges (clipped).
fn band_edges(nodes: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut e = vec![lo];
    for w in nodes.windows(2) {
        let mid = (w[0] * w[1]).sqrt();
        if mid > *e.last().expect("non-empty") && mid < hi {
            e.push(mid);
        }
    }
    e.push(hi);
    e
}

fn tidal(resonance: &Resonance, population: &SubhaloPopulation, table: &ResponseTable) -> f64 {
    let weights = speed_node_weights(population, table);
    let v_total: f64 = weights.iter().sum();
    let mf = &population.mass_function;
    let b_max = population.max_impact_parameter;
    let mass_edges = band_edges(&table.masses_msun, mf.mass_min, mf.mass_max);
    // b bands: [0, b_min], then one band per b node (midpoints), up to b_max
    let b_nodes: Vec<f64> = table
        .impact_parameters_kpc
        .iter()
        .copied()
        .filter(|&b| b < b_max)
        .collect();
    let mut b_edges = vec![0.0];
    if let Some(&first) = b_nodes.first() {
        b_edges.extend(band_edges(&b_nodes, first, b_max));
    } else {
        b_edges.push(b_max);
    }
    let mut total = 0.0;
    for mw in mass_edges.windows(2) {
        let (lo, hi) = (mw[0].max(mf.mass_min), mw[1].min(mf.mass_max));
        if hi <= lo {
            continue;
        }
        let mut band_population = *population;
        band_population.mass_function.mass_min = lo;
        band_population.mass_function.mass_max = hi;
        let d = diffusion_by_band(
            resonance,
            &band_population,
            &b_edges,
            true,
            &TidalQuadrature::STANDARD,
        );
        let m_c = (lo * hi).sqrt();
        for (band, d_band) in d.iter().enumerate() {
            let r = {
                // band 0 (below the smallest b) at the smallest b's values
                let b_c = b_nodes
                    .get(band.saturating_sub(1))
                    .copied()
                    .unwrap_or(b_max);
                weights
                    .iter()
                    .enumerate()
                    .map(|(k, w)| w * table.at_speed_node(KickFrame::GalacticCentre, m_c, b_c, k))
                    .sum::<f64>()
                    / v_total
            };
            total += d_band * r;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_node_weights_sum_to_the_velocity_integral() {
        let p =
            SubhaloPopulation::paper_fiducial(crate::subhalo::SubhaloProfile::plummer(1.0), 229.97);
        let t = ResponseTable::unit(vec![1e8], vec![1.0], vec![150.0, 300.0, 450.0, 650.0]);
        let w = speed_node_weights(&p, &t);
        let v = p.velocities.velocity_integral();
        assert!(((w.iter().sum::<f64>() - v) / v).abs() < 1e-12);
        assert!(w.iter().all(|&x| x > 0.0));
    }
}
