//! `erasure kick-response --direct N`: the calibrated D_II estimated directly, with no response
//! table, from N encounters drawn from the D_II integrand and each measured by orbit.
//!
//! # Why
//!
//! `diffusion::calibrated` folds the table R(M, b, u) of `erasure kick-response` into D_II by
//! interpolation between its nodes; where R falls by decades across a b interval, or changes
//! below the lowest speed node (a third of the impulse D_II comes from slower encounters), the
//! fold is biased by an amount the table's own errors do not show. The direct estimate needs no
//! interpolation: it is the reference the fold is judged against.
//!
//! # The estimator
//!
//! (M, b, u) are drawn from the fixed-centre impulse D_II's own integrand
//! (`diffusion::integrand_sampler`), then the direction, impact azimuth and libration phase as
//! one kick-response sample draws them (`orbit::kick_response::draw`); `ResponseSpec::measure`
//! flies the encounter in both frames. With m_j = m(M_j, b_j, u_j) the fixed-centre impulse's
//! mean square given (M, b, u), any kick X has (1/2) integral dGamma <X^2> = D_imp E[X^2/m]
//! (D_imp the closed-form impulse D_II over the mass range). Per frame, with s_j = Delta I_sim,
//! i_j = Delta I_imp,meas and e_j the exact impulse's Delta I of that frame, and the means
//! A = mean(s^2/m), B = mean(i^2/m), C = mean(e^2/m):
//!
//! ```text
//! fixed centre:     D_cal    = D_imp mean_j( s_j^2/m_j  C_c(j)/B_c(j) )
//! Galactic centre:  D_cal,GC = D_imp mean_j( s_GC,j^2/m_j  C_c(j)/B_c(j) )
//! ```
//!
//! with B_c and C_c the means of i^2/m and e^2/m of the fixed-centre frame over the encounters
//! of c(j), the kick-response grid cell nearest to encounter j in (ln M, ln b, ln u): B_c/C_c is
//! the read-out's own bias (the mean square it reads for an exact impulse, over the mean square
//! that impulse has) where the encounter is, so s^2 C/B is the real kick's mean square. Local,
//! because the bias is not constant: 1.14 where D_cal lives (b = 2.5-25 kpc, u > 250 km/s) against
//! 1.11 averaged over D_imp (fiducial, 1e5 encounters), so one global A/B (A, B, C the means of
//! s^2/m, i^2/m, e^2/m over all encounters) reads D_cal 3% high; it is reported as `response`.
//! The table's R = sum s^2 / sum i^2 corrects each cell by its own bias likewise, and its R'_GC
//! divides by the fixed-centre frame's i, as this does. Per-encounter e^2/i^2 would be exact
//! but blows up where a geometry's impulse nearly vanishes (i^2/m down to 1e-13 while s^2/m is
//! 0.3); the cell's ratio of means does not. In the fixed-centre frame C = 1 in expectation by
//! construction of q for a star at r_res; on orbits C = E[(R(t_enc)/r_res)^2], the star's radial
//! excursion, which i and s share. In the Galactic-centre frame D_imp C_GC is the tidal
//! impulse's D, which must agree with the quadrature `diffusion::tidal::diffusion_coefficient`
//! (a check). Errors: the standard error of the mean of the corrected terms (the cells' B and C
//! are means over many encounters; their own noise is left out).
//!
//! # Heavy tails
//!
//! A standard error of a mean is only as good as the terms' variance is finite. Each frame
//! reports Hill's tail index alpha of its terms s^2/m C_c/B_c (`math::tail`, over the largest
//! max(n/1000, 10)) and the share of D_cal its largest 0.1% carry. On the fiducial 200000
//! encounters the fixed-centre terms have alpha = 3.06 +- 0.22 (the largest 0.1% carry 10% of
//! D_cal): the variance is finite and the error is a standard error. The Galactic-centre terms
//! have alpha = 1.49 +- 0.11 (the largest 0.1% carry 38%): their variance diverges over the
//! range sampled, so that frame's quoted error understates its real error and its estimate is
//! more likely low than high; the text output says so whenever alpha < 2.
//!
//! Masses: the kick-response's `[kick_response]` mass range, where D_II lives; encounters
//! outside it are taken at R = 1 (`*_all_masses` adds their closed-form or quadrature D, and
//! `impulse_fraction_outside_masses` says how much of D_imp that is).
//!
//! # Streams and threads
//!
//! Encounter j draws (M, b, u) and then its direction, azimuth and phase from
//! `rng::star_stream(seed ^ STREAM_TAG, j)`; the encounters are measured on rayon and reduced
//! in index order, so the result does not depend on the thread count.

use super::ReportError;
use super::kick_response::{orbit_failure, spec};
use crate::diffusion::integrand_sampler::IntegrandSampler;
use crate::diffusion::tidal::{TidalQuadrature, diffusion_coefficient as tidal_diffusion};
use crate::math::tail::{hill_tail_index, largest_share};
use crate::orbit::failure::ResponseFailure;
use crate::orbit::kick_response::{ResponseSpec, Sample, draw};
use crate::rng::star_stream;
use crate::scenario::Scenario;
use crate::subhalo::{KickFrame, SubhaloPopulation};
use crate::units::per_time_unit_to_per_gyr;
use rayon::prelude::*;
use serde::Serialize;

/// Tag xor-ed into the seed for the encounters' streams: "direct_c".
pub const STREAM_TAG: u64 = 0x6469_7265_6374_5f63;

/// One drawn encounter and its measurements in both frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectEncounter {
    pub mass: f64,
    pub impact_parameter: f64,
    pub speed: f64,
    /// m(M, b, u), (kpc km/s)^2.
    pub mean_square_impulse: f64,
    pub inertial: Sample,
    pub galactic_centre: Sample,
}

/// A value and its standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub error: f64,
}

/// One frame's direct estimate (module docs); D in kpc^2 km^2 s^-2 Gyr^-1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrameEstimate {
    pub frame: KickFrame,
    /// D_cal over the mass range.
    pub d_calibrated_kpc2_km2_s2_per_gyr: Estimate,
    /// D_cal plus the frame's impulse D outside the mass range (R = 1 there).
    pub d_calibrated_all_masses_kpc2_km2_s2_per_gyr: Estimate,
    /// D_imp C: the frame's exact-impulse D over the mass range, by the same draws.
    pub d_impulse_sampled_kpc2_km2_s2_per_gyr: Estimate,
    /// The same by quadrature (closed form, fixed centre; `diffusion::tidal`, Galactic centre).
    pub d_impulse_quadrature_kpc2_km2_s2_per_gyr: f64,
    /// A/B with one global read-out bias (module docs): a check, not D_cal/D_imp.
    pub response: Estimate,
    /// C = mean(e^2/m).
    pub mean_exact_impulse_over_model: Estimate,
    /// B = mean(i^2/m): the read-out's mean square of an exact impulse.
    pub mean_measured_impulse_over_model: Estimate,
    /// A = mean(s^2/m).
    pub mean_simulated_over_model: Estimate,
    /// How heavy the tail of the D_cal terms is (module docs: heavy tails).
    pub tail: Tail,
}

/// The upper tail of one frame's D_cal terms s^2/m C_c/B_c (`math::tail`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tail {
    /// Hill's tail index over the `largest` largest terms (None with too few terms).
    pub index: Option<f64>,
    pub index_error: Option<f64>,
    pub largest: usize,
    /// The share of D_cal carried by the largest 0.1% of the encounters.
    pub share_of_largest_tenth_percent: f64,
}

impl Tail {
    /// Whether the index is measured and below 2, so that the terms' variance diverges and the
    /// standard error of D_cal understates its error.
    pub fn infinite_variance(&self) -> bool {
        self.index.is_some_and(|a| a < 2.0)
    }
}

/// The tail of `terms`: Hill over the largest max(ceil(n/1000), 10).
pub fn tail_of(terms: &[f64]) -> Tail {
    let largest = terms.len().div_ceil(1000).max(10);
    let hill = hill_tail_index(terms, largest);
    Tail {
        index: hill.map(|h| h.0),
        index_error: hill.map(|h| h.1),
        largest,
        share_of_largest_tenth_percent: largest_share(terms, 1e-3),
    }
}

/// The share of D_cal (sum of s^2/m over the bin over the total) in one (b, u) bin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ShareBin {
    pub impact_parameter_lo_kpc: f64,
    pub impact_parameter_hi_kpc: f64,
    pub speed_lo_km_s: f64,
    pub speed_hi_km_s: f64,
    pub encounters: usize,
    /// The bin's share of the fixed-centre D_imp (sum e^2/m).
    pub share_impulse: f64,
    pub share_calibrated_inertial: f64,
    pub share_calibrated_galactic_centre: f64,
}

/// The result of `erasure kick-response --direct N`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DirectCalibration {
    pub encounters: usize,
    pub mass_min_msun: f64,
    pub mass_max_msun: f64,
    /// The closed-form fixed-centre impulse D_II over the mass range.
    pub d_impulse_kpc2_km2_s2_per_gyr: f64,
    /// The same over the population's whole mass range.
    pub d_impulse_all_masses_kpc2_km2_s2_per_gyr: f64,
    pub impulse_fraction_outside_masses: f64,
    /// The tidal impulse D by quadrature over the mass range.
    pub d_tidal_kpc2_km2_s2_per_gyr: f64,
    pub d_tidal_all_masses_kpc2_km2_s2_per_gyr: f64,
    pub inertial: FrameEstimate,
    pub galactic_centre: FrameEstimate,
    pub shares: Vec<ShareBin>,
    /// The drawn encounters (not serialised).
    #[serde(skip)]
    pub samples: Vec<DirectEncounter>,
}

/// prod_k mean(columns_k)^(p_k) and its standard error by the delta method (module docs).
pub fn product_of_means(columns: &[(&[f64], i32)]) -> Estimate {
    let n = columns[0].0.len();
    let means: Vec<f64> = columns
        .iter()
        .map(|(c, _)| c.iter().sum::<f64>() / n as f64)
        .collect();
    let value = columns
        .iter()
        .zip(&means)
        .map(|((_, p), m)| m.powi(*p))
        .product::<f64>();
    let influence: Vec<f64> = (0..n)
        .map(|j| {
            columns
                .iter()
                .zip(&means)
                .map(|((c, p), m)| *p as f64 * c[j] / m)
                .sum()
        })
        .collect();
    let mean_g = influence.iter().sum::<f64>() / n as f64;
    let var = influence.iter().map(|g| (g - mean_g).powi(2)).sum::<f64>() / (n as f64 - 1.0);
    Estimate {
        value,
        error: value.abs() * (var / n as f64).sqrt(),
    }
}

fn scaled(e: Estimate, k: f64) -> Estimate {
    Estimate {
        value: e.value * k,
        error: e.error * k.abs(),
    }
}

/// The population restricted to masses [lo, hi].
fn restricted(population: &SubhaloPopulation, lo: f64, hi: f64) -> SubhaloPopulation {
    let mut p = *population;
    p.mass_function.mass_min = lo.max(p.mass_function.mass_min);
    p.mass_function.mass_max = hi.min(p.mass_function.mass_max);
    p
}

/// One frame's estimate from (s^2/m, i^2/m, e^2/m) per encounter and the fixed-centre frame's
/// read-out correction C_c/B_c of each encounter's cell; D in internal units on entry (`d_imp`,
/// `d_quadrature`, `d_outside`), per Gyr on exit.
pub fn frame_estimate(
    frame: KickFrame,
    weights: &[(f64, f64, f64)],
    correction: &[f64],
    d_imp: f64,
    d_quadrature: f64,
    d_outside: f64,
) -> FrameEstimate {
    let a: Vec<f64> = weights.iter().map(|w| w.0).collect();
    let b: Vec<f64> = weights.iter().map(|w| w.1).collect();
    let c: Vec<f64> = weights.iter().map(|w| w.2).collect();
    let corrected: Vec<f64> = a.iter().zip(correction).map(|(x, k)| x * k).collect();
    let gyr = per_time_unit_to_per_gyr(1.0);
    let d_cal = scaled(product_of_means(&[(&corrected, 1)]), d_imp * gyr);
    FrameEstimate {
        frame,
        d_calibrated_kpc2_km2_s2_per_gyr: d_cal,
        d_calibrated_all_masses_kpc2_km2_s2_per_gyr: Estimate {
            value: d_cal.value + d_outside * gyr,
            error: d_cal.error,
        },
        d_impulse_sampled_kpc2_km2_s2_per_gyr: scaled(product_of_means(&[(&c, 1)]), d_imp * gyr),
        d_impulse_quadrature_kpc2_km2_s2_per_gyr: d_quadrature * gyr,
        response: product_of_means(&[(&a, 1), (&b, -1)]),
        mean_exact_impulse_over_model: product_of_means(&[(&c, 1)]),
        mean_measured_impulse_over_model: product_of_means(&[(&b, 1)]),
        mean_simulated_over_model: product_of_means(&[(&a, 1)]),
        tail: tail_of(&corrected),
    }
}

/// The index of the node of `nodes` nearest to `x` in ln.
fn nearest(nodes: &[f64], x: f64) -> usize {
    let l = x.ln();
    (0..nodes.len())
        .min_by(|&i, &j| {
            (nodes[i].ln() - l)
                .abs()
                .total_cmp(&(nodes[j].ln() - l).abs())
        })
        .expect("a grid has nodes")
}

/// C_c/B_c of each encounter's nearest grid cell c (module docs), from the fixed-centre
/// (i^2/m, e^2/m) of every encounter.
fn read_out_corrections(
    sp: &ResponseSpec,
    samples: &[DirectEncounter],
    fixed: &[(f64, f64, f64)],
) -> Vec<f64> {
    let (nb, nu) = (sp.impact_parameters.len(), sp.speeds.len());
    let cell = |s: &DirectEncounter| {
        (nearest(&sp.masses, s.mass) * nb + nearest(&sp.impact_parameters, s.impact_parameter)) * nu
            + nearest(&sp.speeds, s.speed)
    };
    let cells: Vec<usize> = samples.iter().map(cell).collect();
    let mut sums = vec![(0.0, 0.0); sp.masses.len() * nb * nu];
    for (&c, w) in cells.iter().zip(fixed) {
        sums[c].0 += w.1;
        sums[c].1 += w.2;
    }
    cells.iter().map(|&c| sums[c].1 / sums[c].0).collect()
}

/// (M, b, u) and the direction draws of encounter `j` (module docs).
pub fn encounter_draw(
    sampler: &IntegrandSampler,
    sp: &ResponseSpec,
    j: usize,
) -> ((f64, f64, f64), crate::orbit::kick_response::Draw) {
    let mut rng = star_stream(sp.seed ^ STREAM_TAG, j as u64);
    let (m, b, u) = sampler.encounter(&mut rng);
    let d = draw(&mut rng, sp.velocities.concentration(u));
    ((m, b, u), d)
}

/// The shares of D_cal by b (edges 0, then decades from the kick-response grid's smallest b up to
/// b_max) and u (0, the grid's speed nodes, infinity).
fn shares(sp: &ResponseSpec, samples: &[DirectEncounter]) -> Vec<ShareBin> {
    let b_max = sp.impact_parameters[sp.impact_parameters.len() - 1];
    let mut b_edges = vec![0.0];
    let mut edge = sp.impact_parameters[0];
    while edge < b_max {
        b_edges.push(edge);
        edge *= 10.0;
    }
    b_edges.push(b_max);
    let mut u_edges = vec![0.0];
    u_edges.extend(&sp.speeds);
    u_edges.push(f64::INFINITY);
    let total = |f: &dyn Fn(&DirectEncounter) -> f64| samples.iter().map(f).sum::<f64>();
    let e = |s: &DirectEncounter| s.inertial.delta_i_impulse.powi(2) / s.mean_square_impulse;
    let fc = |s: &DirectEncounter| s.inertial.delta_i_sim.powi(2) / s.mean_square_impulse;
    let gc = |s: &DirectEncounter| s.galactic_centre.delta_i_sim.powi(2) / s.mean_square_impulse;
    let (te, tfc, tgc) = (total(&e), total(&fc), total(&gc));
    let mut bins = Vec::new();
    for bw in b_edges.windows(2) {
        for uw in u_edges.windows(2) {
            let inside: Vec<&DirectEncounter> = samples
                .iter()
                .filter(|s| {
                    // the last b bin closes at b_max
                    s.impact_parameter >= bw[0]
                        && (s.impact_parameter < bw[1] || bw[1] == b_edges[b_edges.len() - 1])
                        && s.speed >= uw[0]
                        && s.speed < uw[1]
                })
                .collect();
            // folded from +0 (an empty sum of f64 is -0)
            let sum =
                |f: &dyn Fn(&DirectEncounter) -> f64| inside.iter().fold(0.0, |acc, s| acc + f(s));
            bins.push(ShareBin {
                impact_parameter_lo_kpc: bw[0],
                impact_parameter_hi_kpc: bw[1],
                speed_lo_km_s: uw[0],
                speed_hi_km_s: uw[1],
                encounters: inside.len(),
                share_impulse: sum(&e) / te,
                share_calibrated_inertial: sum(&fc) / tfc,
                share_calibrated_galactic_centre: sum(&gc) / tgc,
            });
        }
    }
    bins
}

/// The direct estimate of scenario `s` from `encounters` encounters (pure; `tick` once per
/// flyby, two per encounter). At least two encounters.
pub fn direct_calibration(
    s: &Scenario,
    encounters: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<DirectCalibration, ReportError> {
    if encounters < 2 {
        return Err(ReportError::Invalid(format!(
            "--direct {encounters}: allowed: at least 2 encounters (the standard errors need two)"
        )));
    }
    let sp = spec(s)?;
    let population = s.population();
    let k = &s.kick_response;
    let mf = &population.mass_function;
    if k.mass_min.max(mf.mass_min) >= k.mass_max.min(mf.mass_max) {
        return Err(ReportError::Invalid(format!(
            "kick_response.mass_min_msun = {:e} and kick_response.mass_max_msun = {:e} leave no \
             masses of the population (subhaloes.mass_min_msun = {:e} to mass_max_msun = {:e}); \
             allowed with --direct: ranges that overlap in an interval (the encounters are drawn \
             from the D_II integrand over it)",
            k.mass_min, k.mass_max, mf.mass_min, mf.mass_max
        )));
    }
    let sampler = IntegrandSampler::new(&population, &sp.resonance, k.mass_min, k.mass_max);
    let (tau_lib, _) = sp
        .libration_period()
        .map_err(|e| orbit_failure(s, ResponseFailure::Libration(e), false))?;
    let samples: Vec<DirectEncounter> = (0..encounters)
        .into_par_iter()
        .map(|j| {
            let ((m, b, u), d) = encounter_draw(&sampler, &sp, j);
            let one = |frame| {
                let out = sp
                    .measure(frame, m, b, u, &d, tau_lib)
                    .map_err(|e| sp.cell_failure(frame, (m, b, u), j, &d, tau_lib, e));
                tick();
                out
            };
            Ok(DirectEncounter {
                mass: m,
                impact_parameter: b,
                speed: u,
                mean_square_impulse: sampler.mean_square_impulse(m, b, u),
                inertial: one(KickFrame::FixedCentre)?,
                galactic_centre: one(KickFrame::GalacticCentre)?,
            })
        })
        .collect::<Result<_, _>>()
        .map_err(|c| orbit_failure(s, ResponseFailure::Cell(c), false))?;
    Ok(estimate(&sp, &sampler, samples))
}

/// The estimates and shares of measured `samples` drawn from `sampler`.
pub fn estimate(
    sp: &ResponseSpec,
    sampler: &IntegrandSampler,
    samples: Vec<DirectEncounter>,
) -> DirectCalibration {
    let population = &sampler.population;
    let resonance = &sampler.resonance;
    let (lo, hi) = (sampler.mass_lo, sampler.mass_hi);
    let d_imp = sampler.impulse_diffusion();
    let d_imp_all = crate::diffusion::diffusion_coefficient_between(
        resonance,
        population,
        population.mass_function.mass_min,
        population.mass_function.mass_max,
    );
    let q = &TidalQuadrature::STANDARD;
    let d_tidal = tidal_diffusion(resonance, &restricted(population, lo, hi), true, q);
    let d_tidal_all = tidal_diffusion(resonance, population, true, q);
    let weights = |f: &dyn Fn(&DirectEncounter) -> Sample| -> Vec<(f64, f64, f64)> {
        samples
            .iter()
            .map(|s| {
                let x = f(s);
                let m = s.mean_square_impulse;
                (
                    x.delta_i_sim.powi(2) / m,
                    x.delta_i_impulse_measured.powi(2) / m,
                    x.delta_i_impulse.powi(2) / m,
                )
            })
            .collect()
    };
    let gyr = per_time_unit_to_per_gyr(1.0);
    let fixed = weights(&|s| s.inertial);
    let correction = read_out_corrections(sp, &samples, &fixed);
    DirectCalibration {
        encounters: samples.len(),
        mass_min_msun: lo,
        mass_max_msun: hi,
        d_impulse_kpc2_km2_s2_per_gyr: d_imp * gyr,
        d_impulse_all_masses_kpc2_km2_s2_per_gyr: d_imp_all * gyr,
        impulse_fraction_outside_masses: (d_imp_all - d_imp) / d_imp_all,
        d_tidal_kpc2_km2_s2_per_gyr: d_tidal * gyr,
        d_tidal_all_masses_kpc2_km2_s2_per_gyr: d_tidal_all * gyr,
        inertial: frame_estimate(
            KickFrame::FixedCentre,
            &fixed,
            &correction,
            d_imp,
            d_imp,
            d_imp_all - d_imp,
        ),
        galactic_centre: frame_estimate(
            KickFrame::GalacticCentre,
            &weights(&|s| s.galactic_centre),
            &correction,
            d_imp,
            d_tidal,
            d_tidal_all - d_tidal,
        ),
        shares: shares(sp, &samples),
        samples,
    }
}
