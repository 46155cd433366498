//! The encounter Monte Carlo (DESIGN.md 2.5). Owned by the Monte Carlo work (H3).
