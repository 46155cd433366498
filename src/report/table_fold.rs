//! What a response table gives when folded into D_II, and how much of that rests on cells it
//! does not resolve: the calibrated D_II of both frames over the table's mass range (the range
//! `kick-response --direct` estimates, so the two compare), its spread over the table's errors,
//! and the share of it carried by cells whose relative error exceeds
//! [`LOOSE_CELL_RELATIVE_ERROR`].
//!
//! A cell's share (of every cell: the refinement allocates flybys by it) is R_c dD/dR_c, by a
//! one-sided difference (R_c scaled by 1 + 1e-4): the fold is linear in the table's values
//! (`subhalo::response` interpolates linearly in R), so the difference is exact to rounding and
//! the shares sum to 1.

use crate::diffusion::calibrated::{calibrated_diffusion_coefficient, calibrated_diffusion_spread};
use crate::diffusion::diffusion_coefficient_between;
use crate::diffusion::tidal::{TidalQuadrature, diffusion_coefficient as tidal_diffusion};
use crate::resonance::Resonance;
use crate::subhalo::response::ResponseTable;
use crate::subhalo::{KickFrame, SubhaloPopulation};
use crate::units::per_time_unit_to_per_gyr;
use rayon::prelude::*;
use serde::Serialize;

/// A cell whose error is more than this fraction of its R is loose.
pub const LOOSE_CELL_RELATIVE_ERROR: f64 = 0.5;

/// The largest share of D_cal a loose cell may carry (`report::kick_response` refines the
/// cells above it).
pub const LOOSE_CELL_SHARE_LIMIT: f64 = 0.01;

/// Replicas of the table drawn for the fold's spread.
pub const SPREAD_REPLICAS: usize = 64;

/// One frame's fold; D in kpc^2 km^2 s^-2 Gyr^-1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameFold {
    pub frame: KickFrame,
    pub d_calibrated_kpc2_km2_s2_per_gyr: f64,
    /// The standard deviation of the fold over tables drawn from the cells' errors.
    pub d_calibrated_error_kpc2_km2_s2_per_gyr: f64,
    /// The frame's impulse D over the same masses (closed form; tidal quadrature).
    pub d_impulse_kpc2_km2_s2_per_gyr: f64,
    /// Cells with relative error above `LOOSE_CELL_RELATIVE_ERROR`, and their share of D_cal.
    pub loose_cells: usize,
    pub loose_share: f64,
    /// Every loose cell, largest share first.
    pub loose: Vec<LooseCell>,
    /// The share of D_cal from b below the table's smallest b, where R is held.
    pub share_below_smallest_impact_parameter: f64,
    /// Every cell's share of D_cal, row-major (M, b, u).
    pub cell_shares: Vec<f64>,
}

/// A cell whose error exceeds `LOOSE_CELL_RELATIVE_ERROR` of its R.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LooseCell {
    /// Row-major (M, b, u) index.
    pub index: usize,
    pub mass_msun: f64,
    pub impact_parameter_kpc: f64,
    pub speed_km_s: f64,
    pub relative_error: f64,
    /// R_c dD/dR_c / D_cal.
    pub share: f64,
}

impl FrameFold {
    /// The loose cells carrying more than `limit` of D_cal.
    pub fn loose_above(&self, limit: f64) -> impl Iterator<Item = &LooseCell> {
        self.loose.iter().filter(move |c| c.share > limit)
    }
}

/// Both frames' folds over masses [mass_min, mass_max].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableFold {
    pub mass_min_msun: f64,
    pub mass_max_msun: f64,
    pub loose_cell_relative_error: f64,
    pub inertial: FrameFold,
    pub galactic_centre: FrameFold,
}

/// The column of `table` that the fold of `frame` reads, and its errors.
fn column(table: &mut ResponseTable, frame: KickFrame) -> (&mut Vec<f64>, Vec<f64>) {
    match frame {
        KickFrame::FixedCentre => {
            let e = table.response_inertial_error.clone();
            (&mut table.response_inertial, e)
        }
        KickFrame::GalacticCentre if table.has_per_fixed_impulse() => {
            let e = table
                .response_galactic_centre_per_fixed_impulse_error
                .clone();
            (&mut table.response_galactic_centre_per_fixed_impulse, e)
        }
        KickFrame::GalacticCentre => {
            let e = table.response_galactic_centre_error.clone();
            (&mut table.response_galactic_centre, e)
        }
    }
}

/// One frame's D_cal and its spread, in kpc^2 km^2 s^-2 Gyr^-1: the first two numbers of a
/// [`FrameFold`], without the cells' shares (which cost a fold per cell).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrameValue {
    pub frame: KickFrame,
    pub d_calibrated_kpc2_km2_s2_per_gyr: f64,
    pub d_calibrated_error_kpc2_km2_s2_per_gyr: f64,
}

/// (D_cal, its spread over `SPREAD_REPLICAS` tables drawn from the errors), internal units.
fn value_and_spread(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    frame: KickFrame,
    seed: u64,
) -> (f64, f64) {
    let d = calibrated_diffusion_coefficient(resonance, population, table, frame);
    let (_, spread) =
        calibrated_diffusion_spread(resonance, population, table, frame, SPREAD_REPLICAS, seed);
    (d, spread)
}

fn frame_fold(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    frame: KickFrame,
    seed: u64,
) -> FrameFold {
    let gyr = per_time_unit_to_per_gyr(1.0);
    let (d, spread) = value_and_spread(resonance, population, table, frame, seed);
    let mf = &population.mass_function;
    let d_impulse = match frame {
        KickFrame::FixedCentre => {
            diffusion_coefficient_between(resonance, population, mf.mass_min, mf.mass_max)
        }
        KickFrame::GalacticCentre => {
            tidal_diffusion(resonance, population, true, &TidalQuadrature::STANDARD)
        }
    };
    let (nb, nu) = (table.impact_parameters_kpc.len(), table.speeds_km_s.len());
    let mut probe = table.clone();
    let (values, errors): (Vec<f64>, Vec<f64>) = {
        let (v, e) = column(&mut probe, frame);
        (v.clone(), e)
    };
    let h = 1e-4;
    let shares: Vec<f64> = (0..values.len())
        .into_par_iter()
        .map(|c| {
            if values[c] <= 0.0 {
                return 0.0;
            }
            let mut probe = probe.clone();
            column(&mut probe, frame).0[c] = values[c] * (1.0 + h);
            let d_c = calibrated_diffusion_coefficient(resonance, population, &probe, frame);
            (d_c - d) / (h * d)
        })
        .collect();
    let mut loose: Vec<LooseCell> = (0..values.len())
        .filter(|&c| values[c] > 0.0 && errors[c] > LOOSE_CELL_RELATIVE_ERROR * values[c])
        .map(|c| LooseCell {
            index: c,
            mass_msun: table.masses_msun[c / (nb * nu)],
            impact_parameter_kpc: table.impact_parameters_kpc[(c / nu) % nb],
            speed_km_s: table.speeds_km_s[c % nu],
            relative_error: errors[c] / values[c],
            share: shares[c],
        })
        .collect();
    loose.sort_by(|a, b| b.share.total_cmp(&a.share));
    let loose_share = loose.iter().map(|c| c.share).sum();
    let mut inner = *population;
    inner.max_impact_parameter =
        table.impact_parameters_kpc[0].min(population.max_impact_parameter);
    let d_inner = calibrated_diffusion_coefficient(resonance, &inner, table, frame);
    FrameFold {
        frame,
        share_below_smallest_impact_parameter: d_inner / d,
        cell_shares: shares,
        d_calibrated_kpc2_km2_s2_per_gyr: d * gyr,
        d_calibrated_error_kpc2_km2_s2_per_gyr: spread * gyr,
        d_impulse_kpc2_km2_s2_per_gyr: d_impulse * gyr,
        loose_cells: loose.len(),
        loose_share,
        loose,
    }
}

/// `population` with its masses clipped to [mass_min, mass_max].
fn within(population: &SubhaloPopulation, (mass_min, mass_max): (f64, f64)) -> SubhaloPopulation {
    let mut p = *population;
    p.mass_function.mass_min = mass_min.max(p.mass_function.mass_min);
    p.mass_function.mass_max = mass_max.min(p.mass_function.mass_max);
    p
}

/// D_cal and its spread of both frames (fixed centre, then Galactic centre), exactly as
/// [`table_fold`] reports them, without the cells' shares.
pub fn table_fold_values(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    masses: (f64, f64),
    seed: u64,
) -> [FrameValue; 2] {
    let p = within(population, masses);
    let gyr = per_time_unit_to_per_gyr(1.0);
    [KickFrame::FixedCentre, KickFrame::GalacticCentre].map(|frame| {
        let (d, spread) = value_and_spread(resonance, &p, table, frame, seed);
        FrameValue {
            frame,
            d_calibrated_kpc2_km2_s2_per_gyr: d * gyr,
            d_calibrated_error_kpc2_km2_s2_per_gyr: spread * gyr,
        }
    })
}

/// The fold of `table` over the masses [mass_min, mass_max] of `population` (clipped to its
/// range), both frames; `seed` draws the replicas of the spread.
pub fn table_fold(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    table: &ResponseTable,
    masses: (f64, f64),
    seed: u64,
) -> TableFold {
    let p = within(population, masses);
    TableFold {
        mass_min_msun: p.mass_function.mass_min,
        mass_max_msun: p.mass_function.mass_max,
        loose_cell_relative_error: LOOSE_CELL_RELATIVE_ERROR,
        inertial: frame_fold(resonance, &p, table, KickFrame::FixedCentre, seed),
        galactic_centre: frame_fold(resonance, &p, table, KickFrame::GalacticCentre, seed),
    }
}
