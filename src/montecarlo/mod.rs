//! The encounter Monte Carlo (docs/design.md 2.5): sample the subhalo encounters a resonant star
//! meets, kick an ensemble of stars librating in the resonance pendulum, and measure their
//! diffusion and escape with standard errors, beside the analytic predictions.
//!
//! - `encounter`: the [`EncounterSampler`] trait (so a faster sampler can stand beside the exact
//!   one), the exact sampler of one encounter and its slow-action kick, and Gaussian kicks;
//! - `hybrid`: the hybrid sampler, strong encounters exact and weak ones as Gaussian sums;
//! - `star`: per-star state (serialisable), initial conditions, stepping and first passage;
//! - `ensemble`: stars in parallel, star ranges, results in star order;
//! - `accumulate`: the streaming reduction (mergeable, serialisable accumulators, memory flat in
//!   stars), on `exact_sum`'s exact, mergeable floating-point sums;
//! - `statistics`: estimators with standard errors and 68% intervals valid at any N;
//! - `summary`: the run's setup, its predictions (computed once, before the run), the run itself
//!   ([`run`]) and its reduction to a [`RunSummary`] ([`summarise`]);
//! - `rare`: rare events, the run conditioned on k encounters of a rare class and recombined
//!   with Poisson weights;
//! - `prediction`: the J Fokker-Planck slow-diffusion limit.
//!
//! The analytic quadratures the run sets beside its measurements (the tidal D_II, D_II by
//! impact-parameter band, the free-diffusion survival) live in `crate::diffusion`.
//!
//! Reproducibility: star i of a run with seed s draws only from `crate::rng::star_stream(s, i)`,
//! in the order documented in `star.rs` and `encounter/mod.rs`.

pub mod accumulate;
pub mod checkpoint;
pub mod encounter;
pub mod ensemble;
pub mod exact_sum;
pub mod hybrid;
pub mod orbits;
pub mod prediction;
pub mod rare;
pub mod star;
pub mod statistics;
pub mod summary;

pub use accumulate::EnsembleAccumulator;
pub use encounter::{Encounter, EncounterSampler, ExactSampler};
pub use ensemble::{EnsembleSpec, StarRecord, StarRow};
pub use star::{Initial, Mode, StarDynamics, StarState};
pub use summary::{Predictions, RunSetup, RunSummary, run, run_with_stars, summarise};
