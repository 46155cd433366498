//! Subhaloes: density profiles and their impulses, the frame a kick is taken in, the
//! relative-velocity laws and their direction draws, the population (mass function, radial
//! distribution) and the samplers of its laws, and the response table measured from orbits.
//! Paper `sec:single_subhalo`, `sec:many_subhaloes`, appendices; docs/design.md 2.3-2.4.

pub mod impulse;
pub mod population;
pub mod profile;
pub mod response;
pub mod samplers;
pub mod velocity;

pub use impulse::KickFrame;
pub use population::{MassFunction, RadialDistribution, RadialNormalisation, SubhaloPopulation};
pub use profile::{ProfileKind, SubhaloProfile};
pub use velocity::RelativeVelocityLaw;
