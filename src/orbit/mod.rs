//! Test-particle orbits in the barred Galaxy and subhalo flybys (DESIGN.md 2.6).
//!
//! `dop853` (adaptive 8th-order Runge-Kutta with dense output) and `leapfrog` integrate;
//! `potential` and `ferrers` are the 3-D, time-dependent potentials (inertial frame, bar
//! rotating, Galactic centre fixed); `flyby` sets up one star and one subhalo as the paper's
//! simulations do; `grid` runs the (M, b, |w|) grid and its R^2; `map` the (M, r_s) map;
//! `bar_fourier` measures a bar's m = 2 amplitude, monopole circular velocity and resonance
//! radius; `ferrers_fit` fits a Ferrers bar to the analytic one.

pub mod bar_fourier;
pub mod dop853;
pub mod ferrers;
pub mod ferrers_fit;
pub mod flyby;
pub mod grid;
pub mod leapfrog;
pub mod potential;

pub use dop853::{Dop853, IntegrationError, Solution, StepWindow};
pub use ferrers::{FerrersBar, FerrersError};
pub use potential::{AnalyticBar3d, Bar3d, HostGalaxy, MovingSubhalo, Potential, Sum};
