//! The paper's figures and the Monte Carlo figures, drawn from the figure data of
//! `report::figures` ([`FigureData`], computed by `report::figures::all::figure_data`). Each
//! figure is named after its LaTeX label (`fig:separatrix` -> `fig_separatrix.png` / `.svg`).
//! Where a curve depends on a choice docs/design.md settles (the bar normalisation, the
//! mass-function pivot m0, the volume P(r) is normalised over), the paper's choice and ours are
//! both drawn and labelled.
//!
//! Nothing here computes: every number comes from a report; this module only turns reports into
//! [`Figure`]s and states on each how large the runs behind it were. One file per family:
//! [`analytic`] (the paper's analytic figures), [`monte_carlo`], [`flyby`] (flyby maps and the
//! kick response), [`orbits`], [`rare`] (rare events).

pub mod analytic;
pub mod flyby;
pub mod monte_carlo;
pub mod orbits;
pub mod rare;

use super::plot::Figure;
use crate::montecarlo::hybrid::SamplerChoice;
use crate::montecarlo::star::Initial;
use crate::report::figures::FigureDataError;
use crate::report::figures::all::FigureData;
use crate::units;

/// The note of the figures drawn from the runs of `report::variants::mc_run_sets`: their size,
/// duration, sampler and initial condition, "quick: reduced runs" when reduced.
fn mc_note(d: &FigureData) -> String {
    let e = &d.ensemble;
    let sampler = match e.sampler {
        SamplerChoice::Exact => "exact".to_string(),
        SamplerChoice::Hybrid { weak_kick_limit } => {
            format!("hybrid (weak_kick_limit {weak_kick_limit})")
        }
    };
    let initial = match e.initial {
        Initial::Centre => "centre".to_string(),
        Initial::Island => "island".to_string(),
        Initial::Orbit { amplitude } => format!("orbit (amplitude {amplitude})"),
    };
    let size = format!(
        "{} stars per run, {} Gyr, {sampler} sampler, initial {initial}",
        d.sizes.mc_stars,
        units::to_gyr(e.duration),
    );
    if d.sizes.quick {
        format!("quick: reduced runs ({size}). ")
    } else {
        format!("Monte Carlo: {size}. ")
    }
}

/// The note of a figure of `stars` stars (`what`: per what), "quick: reduced runs" when reduced.
fn reduced(d: &FigureData, what: &str, stars: u64) -> String {
    if d.sizes.quick {
        format!("quick: reduced runs ({stars} stars{what}). ")
    } else {
        format!("Monte Carlo: {stars} stars{what}. ")
    }
}

/// The note of `fig:comparison_slow` when its grid is reduced.
fn grid_note(d: &FigureData) -> String {
    match d.sizes.flyby_grid {
        Some((nb, nw, k)) if d.sizes.quick => format!(
            "quick: reduced grid ({nb} b x {nw} |w| x {k} slow angles per mass; the paper's 40 x 40). "
        ),
        _ => String::new(),
    }
}

/// The note of `fig:DeltaI_grid` when its map is reduced.
fn map_note(d: &FigureData) -> String {
    match d.sizes.flyby_map {
        Some((nm, nr, k)) if d.sizes.quick => {
            format!("quick: reduced map ({nm} M x {nr} r_s x {k} slow angles). ")
        }
        _ => String::new(),
    }
}

/// Every figure of `erasure figures`, in the order it lists them: the analytic ones, the flyby
/// ones, then the Monte Carlo ones; the note "quick: reduced ..." on each figure whose data are
/// reduced.
pub fn figures(d: &FigureData) -> Result<Vec<Figure>, FigureDataError> {
    let mut figures = analytic::analytic_figures(&d.analytic, "");
    figures.push(analytic::fig_d_ii_share_by_impact_parameter(
        &d.analytic.base,
        "",
    ));
    figures.push(flyby::fig_kick_response(&d.kick_response, ""));
    figures.push(flyby::fig_delta_i_grid(&d.flyby_maps, &map_note(d)));
    figures.push(flyby::fig_comparison_slow(&d.comparison, &grid_note(d)));
    figures.push(orbits::fig_resonance(&d.orbits.resonance, ""));
    figures.push(orbits::fig_orbits(&d.orbits.main, ""));
    figures.push(orbits::fig_orbits_more(&d.orbits.more, ""));
    figures.extend(monte_carlo::mc_figures(&d.runs, &mc_note(d))?);
    figures.push(monte_carlo::fig_mc_kick_distribution(
        &d.kick_distribution,
        &reduced(d, ", free diffusion, 1 Gyr", d.sizes.distribution_stars),
    ));
    let ensembles: Vec<(&str, _)> = d
        .phase_space
        .iter()
        .map(|(label, p)| (label.as_str(), p))
        .collect();
    figures.push(monte_carlo::fig_mc_phase_space(
        &ensembles,
        d.separatrix(),
        &reduced(d, " per ensemble", d.sizes.phase_space_stars),
    ));
    figures.push(rare::fig_mc_rare_events(
        &d.rare_events.report,
        &rare::rare_event_note(d),
    ));
    Ok(figures)
}
