//! The frame a subhalo's kick is taken in, and the impulses themselves (paper `sec:single_subhalo`,
//! docs/design.md 2.4 and 2.7).

/// In which frame a star is kicked: one concept shared by the Monte Carlo (`[subhaloes] kick`),
/// the flyby orbits (`[flyby] frame`), the measured response table and every report.
///
/// - [`KickFrame::FixedCentre`]: the Galactic centre held fixed, as in the paper; the star's
///   kick is its own straight-line impulse, and orbits are integrated in the inertial frame.
/// - [`KickFrame::GalacticCentre`]: the rigid Galaxy accelerated by the subhalo, so that the
///   star feels the tidal kick, its impulse minus the Galactic centre's from the same straight
///   line; orbits feel a_sub(x) - a_sub(0).
///
/// The user sees two spellings, kept as they were: the Monte Carlo's ([`Self::as_kick_str`],
/// `"fixed_centre"` | `"tidal"`) and the orbits' ([`Self::as_frame_str`], `"inertial"` |
/// `"galactic_centre"`, also its serde encoding in the kick-response JSON).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KickFrame {
    /// The Galactic centre held fixed (the paper).
    #[default]
    #[serde(rename = "inertial")]
    FixedCentre,
    /// The Galactic centre accelerated by the subhalo: the tidal kick.
    #[serde(rename = "galactic_centre")]
    GalacticCentre,
}

impl KickFrame {
    /// The `[subhaloes] kick` spelling, also the runs' JSON and HDF5 value.
    pub fn as_kick_str(self) -> &'static str {
        match self {
            Self::FixedCentre => "fixed_centre",
            Self::GalacticCentre => "tidal",
        }
    }

    /// The `[flyby] frame` spelling, also the kick-response JSON and HDF5 group name.
    pub fn as_frame_str(self) -> &'static str {
        match self {
            Self::FixedCentre => "inertial",
            Self::GalacticCentre => "galactic_centre",
        }
    }

    /// The frame spelt `s` as a `[subhaloes] kick` value, None for any other string.
    pub fn from_kick_str(s: &str) -> Option<Self> {
        [Self::FixedCentre, Self::GalacticCentre]
            .into_iter()
            .find(|f| f.as_kick_str() == s)
    }

    /// The frame spelt `s` as a `[flyby] frame` value, None for any other string.
    pub fn from_frame_str(s: &str) -> Option<Self> {
        [Self::FixedCentre, Self::GalacticCentre]
            .into_iter()
            .find(|f| f.as_frame_str() == s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kick_and_frame_spellings_round_trip() {
        for f in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            assert_eq!(KickFrame::from_kick_str(f.as_kick_str()), Some(f));
            assert_eq!(KickFrame::from_frame_str(f.as_frame_str()), Some(f));
        }
        assert_eq!(KickFrame::from_kick_str("inertial"), None);
        assert_eq!(KickFrame::from_frame_str("tidal"), None);
    }

    #[test]
    fn serde_encoding_is_the_frame_spelling() {
        // the kick-response JSON wrote the orbits' frame enum as "inertial" / "galactic_centre"
        for f in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", f.as_frame_str()));
            assert_eq!(serde_json::from_str::<KickFrame>(&json).unwrap(), f);
        }
    }
}
