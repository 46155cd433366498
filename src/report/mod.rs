//! The report layer: for every command one pure function of a [`Scenario`] returning a typed,
//! serialisable result in external units with unit-suffixed field names (docs/design.md 3). The
//! `--json` output of a command is `serde_json` of its report (beside the
//! [`crate::provenance::Provenance`]); text tables (`output::table`) and HDF5 files
//! (`output::flyby_hdf5`) are views of the same structs. Nothing here prints, draws a progress
//! bar or writes a file: long computations take a `progress` callback, and the command line
//! owns the terminal.
//!
//! - [`analytic()`] ([`analytic::AnalyticReport`]): the paper's analytic model, the erasure mass,
//!   the bars side by side, the tidal D_II;
//! - [`flyby()`], [`flyby_grid`], [`flyby_map`] (module [`mod@flyby`]): test-particle flybys;
//! - [`ferrers_fit()`] ([`ferrers_fit::FerrersFitReport`]): a Ferrers bar fitted to the analytic one;
//! - [`bar`]: what both share about a bar (its resonance, the resonance block, names);
//! - [`run`]: the Monte Carlo's setup and ensemble (its summary is `montecarlo::summary`);
//! - [`scan`]: a product of overrides, one run per point, a summary row per point;
//! - [`rare`]: the rare-event conditioning of a run (`[rare_events]`);
//! - [`orbits`]: sampled flyby orbits and the resonant orbit for the orbit figures;
//! - [`ensemble_views`]: per-star views of ensembles (kick-sum distribution, (theta, x) snapshots);
//! - [`figures`]: every figure's data, by family, and the runs behind them (`figures::all`);
//! - [`validation`]: the tables of `validation/REPORT.md` (the paper's numbers beside ours, the
//!   Monte Carlo's verdicts);
//! - [`format`]: numbers as text, for the reports and the writers of `output` alike;
//! - [`paper`]: the paper's tables and constants with their sources.
//!
//! [`Scenario`]: crate::scenario::Scenario

pub mod analytic;
pub mod bar;
pub mod direct_calibration;
pub mod ensemble_views;
pub mod ferrers_fit;
pub mod figures;
pub mod flyby;
pub mod format;
pub mod kick_response;
pub mod na;
pub mod orbit_comparison;
pub mod orbit_ensemble;
pub mod orbits;
pub mod paper;
pub mod rare;
pub mod run;
pub mod scan;
pub mod table_fold;
pub mod validation;
pub mod variants;

pub use analytic::analytic;
pub use ferrers_fit::ferrers_fit;
pub use flyby::{flyby, flyby_grid, flyby_map};

/// Why a report could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Resonance(#[from] crate::resonance::ResonanceError),
    #[error("the Ferrers bar of [bar] is invalid")]
    Ferrers(#[from] crate::orbit::FerrersError),
    #[error("an orbit integration failed")]
    Integration(#[from] crate::orbit::dop853::IntegrationError),
    /// A flyby's orbit failed: which encounter, and the scenario keys that would help.
    #[error("{failure}; {help}")]
    Encounter {
        failure: Box<crate::orbit::failure::EncounterFailure>,
        help: String,
    },
    /// A kick-response flyby (or the star's libration) failed: which, and the keys that help.
    #[error("{failure}; {help}")]
    KickResponse {
        failure: Box<crate::orbit::failure::ResponseFailure>,
        help: String,
    },
    #[error("{0}")]
    FlybySpan(String),
    #[error("{0}")]
    Invalid(String),
    /// The OS refused a thread: too little memory or address space for its stack, or too
    /// many processes.
    #[error(
        "cannot start the worker threads: the operating system refused a new thread (each needs \
         memory and address space for its stack; a memory limit such as ulimit -v or a cgroup, \
         or a process limit, ulimit -u, can be in the way): try fewer threads (--threads 1) or \
         fewer stars, or raise the limit"
    )]
    Threads(#[from] rayon::ThreadPoolBuildError),
}

/// A finite number, or None (JSON null: t_diff is infinite where D_II vanishes).
pub(crate) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}
