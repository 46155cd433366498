//! Subhaloes: density profiles and their impulses, the relative-velocity laws, and the population
//! (mass function, radial distribution). Paper `sec:single_subhalo`, `sec:many_subhaloes`,
//! appendices; docs/design.md 2.3-2.4.

pub mod population;
pub mod profile;
pub mod velocity;

pub use population::{MassFunction, RadialDistribution, RadialNormalisation, SubhaloPopulation};
pub use profile::{ProfileKind, SubhaloProfile};
pub use velocity::RelativeVelocityLaw;
