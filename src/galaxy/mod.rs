//! The host Galaxy: the cored logarithmic halo and the analytic bar (paper `sec:mathe_background`,
//! docs/design.md 2.1). Potentials in (km/s)^2, radii in kpc, frequencies in km/s/kpc.

pub mod bar;
pub mod halo;

pub use bar::{AnalyticBar, BarNormalisation};
pub use halo::CoredLogHalo;
