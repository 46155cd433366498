//! Quadrature. Thin wrappers so physics code reads as the integral it computes.
//! H1 fills this in (tanh-sinh from the `quadrature` crate, Gauss-Legendre from `gauss-quad`).
