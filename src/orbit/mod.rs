//! Test-particle orbits in the barred Galaxy and subhalo flybys (DESIGN.md 2.6). Owned by the
//! flyby work (H4).
