//! `erasure`: can the dark-matter subhaloes of the Milky Way erase the stars trapped in resonance
//! with the Galactic bar? A seeded Monte Carlo of subhalo encounters kicking stars librating in
//! the resonance pendulum, beside the analytic diffusion model and test-particle flybys of
//! Davies, Dillamore, Belokurov & Necib, "The erasure of Galactic bar resonances by dark matter
//! subhaloes" (the paper, 2026; its equations are cited by their LaTeX labels).
//!
//! Layers, each using only those above it in this list:
//! `units`, `rng`, `math` -> `galaxy` -> `resonance` -> `subhalo` -> `diffusion`, `montecarlo`,
//! `orbit` -> `scenario` -> `report` (one pure, serialisable result per command) -> `output`
//! (JSON, text, HDF5) and `provenance` -> `drive` (runs that save as they go). The command line (clap, progress bars, printing) is the
//! `erasure-cli` package (`cli/`), which only calls this library; validation, tests and benches
//! reach results through `report`.

pub mod diffusion;
pub mod drive;
pub mod galaxy;
pub mod math;
pub mod montecarlo;
pub mod orbit;
pub mod output;
pub mod provenance;
pub mod report;
pub mod resonance;
pub mod rng;
pub mod scenario;
pub mod subhalo;
pub mod units;
