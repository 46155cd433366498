//! Numerical building blocks: root finding, quadrature wrappers and special functions.
//! Physics modules call these; nothing here knows about the Galaxy.

pub mod elliptic;
pub mod gauss;
pub mod quad;
pub mod roots;
pub mod special;
