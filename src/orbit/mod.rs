//! Test-particle orbits in the barred Galaxy and subhalo flybys (docs/design.md 2.6).
//!
//! `dop853` (adaptive 8th-order Runge-Kutta with dense output) and `leapfrog` integrate;
//! `potential` and `ferrers` are the 3-D, time-dependent potentials (inertial frame, bar
//! rotating, Galactic centre fixed); `flyby` sets up one star and one subhalo as the paper's
//! simulations do; `grid` runs the (M, b, |w|) grid with its R^2 and the (M, r_s) map, in
//! parallel and independent of the thread count; `failure` names the orbit that failed; `bar_fourier` measures a bar's m = 2
//! amplitude, monopole circular velocity and resonance radius (so epsilon and r_res can come
//! from any bar); `ferrers_fit` fits a Ferrers bar to the analytic one.
//!
//! Units: kpc, km/s, M_sun, time kpc/(km/s); states are (x, y, z, v_x, v_y, v_z).

pub mod adiabatic_fit;
pub mod bar_fourier;
pub mod cell_statistics;
pub mod dop853;
pub mod failure;
pub mod ferrers;
pub mod ferrers_fit;
pub mod flyby;
pub mod grid;
pub mod kick_response;
pub mod kick_table;
pub mod leapfrog;
pub mod potential;

pub use dop853::{Dop853, IntegrationError, Solution, StepWindow};
pub use ferrers::{FerrersBar, FerrersError};
pub use potential::{AnalyticBar3d, Bar3d, HostGalaxy, MovingSubhalo, Potential, Sum};
