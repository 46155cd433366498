//! Reading and validating scenario files. Owned by the scenario work (H2).

/// The embedded fiducial scenario (the paper's CDM model), run when no file is given.
pub const FIDUCIAL_TOML: &str = include_str!("../../scenarios/fiducial.toml");

/// The whole file as written, every section optional (external units, unit-suffixed keys).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {}
