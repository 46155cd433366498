//! Special functions not in std (erf comes from statrs; elliptic integrals where needed).
