//! The table R(M, b, u) of `erasure kick-response`: every cell of the grid measured by
//! `orbit::kick_response` in both frames, twice (at the cell's K and at K/2, the read-out's
//! convergence test), and reduced to the responses `diffusion::calibrated` and the Monte Carlo
//! use.
//!
//! # Errors
//!
//! A cell's statistical error is the ratio estimator's (`cell_statistics`); its systematic is
//! |R(K) - R(K/2)| on the same draws, the read-out's dependence on how long the subhalo acts
//! and how late the difference is read; the table carries both in quadrature.
//!
//! # The Galactic-centre response per fixed-centre impulse
//!
//! R_GC = sum s_GC^2 / sum i_GC^2 divides by the measured tidal kick, which vanishes in some
//! cells (a distant subhalo pulls the star and the Galactic centre alike), so R_GC there is a
//! ratio of two small, noisy numbers (cells of 40-450 +- 500 were seen). The table also
//! carries R'_GC = sum s_GC^2 / sum i_FC^2, the real Galactic-centre kick's mean square per
//! measured fixed-centre impulse of the same encounters (paired draws): its denominator never
//! vanishes, and D_cal,GC = integral dD_imp,FC R'_GC is folded like the fixed-centre D.
//!
//! # Below the lowest speed node
//!
//! R(u) = R(u_0) (u/u_0)^p with p the smaller of the two frames' measured slopes
//! d ln R/d ln u between the two lowest speed nodes (sums of R over all (M, b) cells, so the
//! cells that carry D set it), clipped to [0, 3]: the slowest fall the measurements allow, not a
//! held constant; less than 1% of the impulse D_II lies there (`SPEED_NODE_SHARES`).

use super::adiabatic_fit::{AdiabaticFit, adiabatic_fit};
use super::cell_statistics::cell_statistics;
use super::failure::ResponseFailure;
use super::kick_response::{Draw, ResponseSpec, Sample};
use crate::subhalo::KickFrame;
use crate::subhalo::response::ResponseTable;
use crate::units;
use rayon::prelude::*;
use serde::Serialize;

/// One (M, b, u) cell in one frame (external units in the names).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellResponse {
    pub mass_msun: f64,
    pub scale_radius_kpc: f64,
    pub impact_parameter_kpc: f64,
    pub speed_km_s: f64,
    /// b/u, Gyr.
    pub crossing_time_gyr: f64,
    /// The cell's K: the subhalo acts over t_enc +- K tau, the read-out starts at t_enc + K tau.
    pub crossing_times: f64,
    /// Flybys measured in the cell (more than `samples_per_cell` in a refined cell).
    pub samples: usize,
    pub slope: f64,
    pub slope_error: f64,
    pub scatter: f64,
    /// sum Delta I_sim^2 / sum Delta I_imp^2 (both measured): enters D_II.
    pub response: f64,
    /// The statistical error of `response`.
    pub response_error: f64,
    /// R measured with K/2 on the same draws.
    pub response_half_window: f64,
    /// |response - response_half_window|: the read-out's systematic.
    pub response_systematic: f64,
    /// sum Delta I_sim^2 of this frame / sum Delta I_imp^2 of the fixed-centre frame (module
    /// docs; equals `response` in the fixed-centre frame), what the fold integrates.
    pub response_per_fixed_impulse: f64,
    /// Its statistical and systematic errors in quadrature.
    pub response_per_fixed_impulse_error: f64,
    /// sum A_sim^2 / sum A_imp^2, A^2 = delta_x0^2 + delta_y0^2: the libration-energy response.
    pub response_energy: f64,
    pub response_energy_error: f64,
    /// The measured Delta I of the exact impulse against the impulse formula (module docs).
    pub measurement_slope: f64,
    pub measurement_slope_error: f64,
    /// sum delta_y0^2 / sum delta_x0^2 of the impulse-kicked orbit.
    pub impulse_angle_share: f64,
    /// sqrt(mean impulse^2), kpc km/s.
    pub rms_impulse_kpc_km_s: f64,
}

/// All cells of one frame, row-major (M, b, u).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameResponse {
    pub frame: KickFrame,
    pub cells: Vec<CellResponse>,
    pub adiabatic_fits: Vec<AdiabaticFit>,
    /// The samples of each cell (HDF5 only).
    #[serde(skip)]
    pub samples: Vec<Vec<Sample>>,
}

/// The result of `erasure kick-response`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KickResponse {
    pub masses_msun: Vec<f64>,
    pub scale_radii_kpc: Vec<f64>,
    pub impact_parameters_kpc: Vec<f64>,
    pub speeds_km_s: Vec<f64>,
    pub speed_quantiles: Vec<f64>,
    /// Flybys per cell before refinement (`report::kick_response` refines loose cells).
    pub samples_per_cell: usize,
    /// The largest and smallest K of a cell.
    pub crossing_times: f64,
    pub min_crossing_times: f64,
    pub tolerance: f64,
    pub star_radius_kpc: f64,
    pub star_speed_km_s: f64,
    /// tau_lib used for the back-propagation, Gyr.
    pub libration_period_gyr: f64,
    /// Whether it was measured on the orbit (else the model's 2 pi/sqrt(|alpha| epsilon)).
    pub libration_period_measured: bool,
    pub radial_period_gyr: f64,
    pub orbital_frequency_km_s_kpc: f64,
    pub epicyclic_frequency_km_s_kpc: f64,
    pub inertial: FrameResponse,
    pub galactic_centre: FrameResponse,
    /// R(M, b, u) of both frames, as `diffusion::calibrated` uses it.
    pub table: ResponseTable,
    pub definition: String,
    pub approximations: String,
}

/// What `definition` says.
pub const DEFINITION: &str = "Delta I = Delta L_z/n_phi of an orbit minus the unperturbed one, read over three \
radial periods after t_enc + K tau (K = tau_lib/tau clamped to [min_crossing_times, crossing_times]), propagated back to t_enc with the linearised pendulum flow about the stable \
point and Hann-averaged; Delta I_sim for the real encounter, Delta I_imp for the orbit kicked at t_enc by the \
frame's exact impulse (the star's straight-line impulse, inertial; the tidal impulse, galactic_centre); \
response R = sum(Delta I_sim^2)/sum(Delta I_imp^2) (enters D_II), slope = sum(sim imp)/sum(imp^2), \
response_energy the same with A^2 = delta_x0^2 + delta_y0^2; response_per_fixed_impulse = sum(Delta I_sim^2) of the frame / sum(Delta I_imp^2) of the fixed-centre frame (paired draws); speed nodes log-spaced between the speeds below which 0.8% and above which 3% of the impulse D_II lies, speed_quantiles the share below each";

/// What `approximations` says.
pub const APPROXIMATIONS: &str = "test particle in the rigid host; subhalo on a straight line at constant w, acting \
for |t - t_enc| < K tau, tapered over its outer half (the kick misses < 2/K^2); the measured Delta I is back-propagated with the linearised \
libration flow about the stable point (tau_lib measured, |alpha| of the model), the same for the real and the \
impulse-kicked orbit; errors: the spread over directions, impact azimuths and slow angles, and in the table the read-out's systematic |R(K) - R(K/2)| in quadrature";

/// Every flyby measured for a table: `blocks[(pass * 2 + frame) * cells + c]` holds cell c's
/// samples in `frame` (0 fixed centre, 1 Galactic centre) at K (pass 0) or K/2 (pass 1).
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredCells {
    pub libration_period: f64,
    pub libration_period_measured: bool,
    /// (M, b, u) of each cell, row-major.
    pub cells: Vec<(f64, f64, f64)>,
    pub blocks: Vec<Vec<Sample>>,
}

const FRAMES: [KickFrame; 2] = [KickFrame::FixedCentre, KickFrame::GalacticCentre];
const FRACTIONS: [f64; 2] = [1.0, 0.5];

/// Flybys to measure for `counts` samples per cell beyond those of `previous`.
pub fn flybys_to_measure(counts: &[usize], previous: Option<&MeasuredCells>) -> usize {
    let have = |c: usize| previous.map_or(0, |p| p.blocks[c].len());
    counts
        .iter()
        .enumerate()
        .map(|(c, &n)| 4 * n.saturating_sub(have(c)))
        .sum()
}

/// Measure every cell of `spec`'s grid to `counts[c]` samples in both frames and both passes,
/// keeping the samples `previous` already has (sample j's draws depend on j only, so a refined
/// cell extends its first samples); `tick` once per flyby, from worker threads.
pub fn measure_cells(
    spec: &ResponseSpec,
    counts: &[usize],
    previous: Option<MeasuredCells>,
    tick: &(dyn Fn() + Sync),
) -> Result<MeasuredCells, ResponseFailure> {
    let (nm, nb, nu) = (
        spec.masses.len(),
        spec.impact_parameters.len(),
        spec.speeds.len(),
    );
    let mut measured = match previous {
        Some(p) => p,
        None => {
            let (libration_period, libration_period_measured) = spec
                .libration_period()
                .map_err(ResponseFailure::Libration)?;
            let cells: Vec<(f64, f64, f64)> = (0..nm * nb * nu)
                .map(|c| {
                    (
                        spec.masses[c / (nb * nu)],
                        spec.impact_parameters[(c / nu) % nb],
                        spec.speeds[c % nu],
                    )
                })
                .collect();
            MeasuredCells {
                libration_period,
                libration_period_measured,
                blocks: vec![Vec::new(); FRACTIONS.len() * FRAMES.len() * cells.len()],
                cells,
            }
        }
    };
    let n_cells = measured.cells.len();
    let tau_lib = measured.libration_period;
    let draws: Vec<Vec<Draw>> = measured
        .cells
        .iter()
        .zip(counts)
        .map(|(&(m, b, u), &n)| spec.first_draws(m, b, u, n))
        .collect();
    // (block, sample) of every flyby still to measure
    let tasks: Vec<(usize, usize)> = (0..measured.blocks.len())
        .flat_map(|k| {
            let c = k % n_cells;
            (measured.blocks[k].len()..counts[c]).map(move |j| (k, j))
        })
        .collect();
    let results: Vec<Sample> = tasks
        .par_iter()
        .map(|&(k, j)| {
            let (pass, f, c) = (k / (2 * n_cells), (k / n_cells) % 2, k % n_cells);
            let (m, b, u) = measured.cells[c];
            let draw = &draws[c][j];
            let out = spec
                .measure_with(FRAMES[f], (m, b, u), draw, tau_lib, FRACTIONS[pass])
                .map_err(|e| spec.cell_failure(FRAMES[f], (m, b, u), j, draw, tau_lib, e));
            tick();
            out
        })
        .collect::<Result<_, _>>()
        .map_err(ResponseFailure::Cell)?;
    for (&(k, _), sample) in tasks.iter().zip(results) {
        measured.blocks[k].push(sample);
    }
    Ok(measured)
}

/// Measure every cell with `spec.samples` flybys and reduce (`assemble`).
pub fn measure_response(
    spec: &ResponseSpec,
    tick: &(dyn Fn() + Sync),
) -> Result<KickResponse, ResponseFailure> {
    let counts =
        vec![spec.samples; spec.masses.len() * spec.impact_parameters.len() * spec.speeds.len()];
    Ok(assemble(spec, &measure_cells(spec, &counts, None, tick)?))
}

/// The table and both frames' cells of measured flybys `measured`.
pub fn assemble(spec: &ResponseSpec, measured: &MeasuredCells) -> KickResponse {
    let cells = &measured.cells;
    let tau_lib = measured.libration_period;
    let block = |pass: usize, f: usize, c: usize| -> &[Sample] {
        &measured.blocks[(pass * 2 + f) * cells.len() + c]
    };
    // the frame's Delta I_sim over the fixed-centre frame's measured impulse, paired by sample
    let per_fixed = |pass: usize, f: usize, c: usize| {
        let paired: Vec<Sample> = block(pass, f, c)
            .iter()
            .zip(block(pass, 0, c))
            .map(|(o, x)| Sample {
                delta_i_impulse_measured: x.delta_i_impulse_measured,
                delta_i_impulse: x.delta_i_impulse,
                ..*o
            })
            .collect();
        cell_statistics(&paired)
    };
    let omega_orbital = spec.host.halo.angular_frequency(spec.star_radius);
    let kappa = spec.host.halo.epicyclic_frequency(spec.star_radius);
    let frame_response = |f: usize| {
        let samples: Vec<Vec<Sample>> = (0..cells.len()).map(|c| block(0, f, c).to_vec()).collect();
        let frames = FRAMES;
        let cell_results: Vec<CellResponse> = cells
            .iter()
            .enumerate()
            .map(|(c, &(m, b, u))| {
                let st = cell_statistics(block(0, f, c));
                let half = cell_statistics(block(1, f, c));
                let (pf, pf_half) = (per_fixed(0, f, c), per_fixed(1, f, c));
                let tau = spec.crossing_time(m, b, u);
                CellResponse {
                    mass_msun: m,
                    scale_radius_kpc: spec.profile.scale_radius(m),
                    impact_parameter_kpc: b,
                    speed_km_s: u,
                    crossing_time_gyr: units::to_gyr(b / u),
                    crossing_times: spec.cell_crossing_times(tau, tau_lib),
                    samples: block(0, f, c).len(),
                    slope: st.slope,
                    slope_error: st.slope_error,
                    scatter: st.scatter,
                    response: st.response,
                    response_error: st.response_error,
                    response_half_window: half.response,
                    response_systematic: (st.response - half.response).abs(),
                    response_per_fixed_impulse: pf.response,
                    response_per_fixed_impulse_error: pf
                        .response_error
                        .hypot(pf.response - pf_half.response),
                    response_energy: st.response_energy,
                    response_energy_error: st.response_energy_error,
                    measurement_slope: st.measurement_slope,
                    measurement_slope_error: st.measurement_slope_error,
                    impulse_angle_share: st.impulse_angle_share,
                    rms_impulse_kpc_km_s: st.rms_impulse,
                }
            })
            .collect();
        let adiabatic_fits = vec![
            adiabatic_fit(&cell_results, "orbital", omega_orbital),
            adiabatic_fit(&cell_results, "epicyclic", kappa),
        ];
        FrameResponse {
            frame: frames[f],
            cells: cell_results,
            adiabatic_fits,
            samples,
        }
    };
    let inertial = frame_response(0);
    let galactic_centre = frame_response(1);
    let values = |fr: &FrameResponse| -> Vec<f64> { fr.cells.iter().map(|c| c.response).collect() };
    let errors = |fr: &FrameResponse| -> Vec<f64> {
        fr.cells
            .iter()
            .map(|c| c.response_error.hypot(c.response_systematic))
            .collect()
    };
    let mut table = ResponseTable {
        masses_msun: spec.masses.clone(),
        impact_parameters_kpc: spec.impact_parameters.clone(),
        speeds_km_s: spec.speeds.clone(),
        response_inertial: values(&inertial),
        response_inertial_error: errors(&inertial),
        response_galactic_centre: values(&galactic_centre),
        response_galactic_centre_error: errors(&galactic_centre),
        response_galactic_centre_per_fixed_impulse: galactic_centre
            .cells
            .iter()
            .map(|c| c.response_per_fixed_impulse)
            .collect(),
        response_galactic_centre_per_fixed_impulse_error: galactic_centre
            .cells
            .iter()
            .map(|c| c.response_per_fixed_impulse_error)
            .collect(),
        low_speed_exponent: 0.0,
    };
    table.low_speed_exponent = table.measured_low_speed_exponent();
    KickResponse {
        masses_msun: spec.masses.clone(),
        scale_radii_kpc: spec
            .masses
            .iter()
            .map(|&m| spec.profile.scale_radius(m))
            .collect(),
        impact_parameters_kpc: spec.impact_parameters.clone(),
        speeds_km_s: spec.speeds.clone(),
        speed_quantiles: spec.speed_quantiles.clone(),
        samples_per_cell: spec.samples,
        crossing_times: spec.crossing_times,
        min_crossing_times: spec.min_crossing_times,
        tolerance: spec.tolerance,
        star_radius_kpc: spec.star_radius,
        star_speed_km_s: spec.star_speed,
        libration_period_gyr: units::to_gyr(tau_lib),
        libration_period_measured: measured.libration_period_measured,
        radial_period_gyr: units::to_gyr(spec.radial_period()),
        orbital_frequency_km_s_kpc: omega_orbital,
        epicyclic_frequency_km_s_kpc: kappa,
        inertial,
        galactic_centre,
        table,
        definition: DEFINITION.to_string(),
        approximations: APPROXIMATIONS.to_string(),
    }
}
