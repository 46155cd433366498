//! Numerical building blocks: root finding, quadrature wrappers, special functions, the tail
//! index of a sample (tail) and the geometry of an encounter (disc points, the plane perpendicular to a direction).
//! Physics modules call these; nothing here knows about the Galaxy.

pub mod elliptic;
pub mod gauss;
pub mod geometry;
pub mod quad;
pub mod roots;
pub mod special;
pub mod tail;
