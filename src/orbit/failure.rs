//! Integration failures of the flyby orbits, named by the encounter or cell whose orbit failed
//! (mass, scale radius, impact parameter, speed, slow angle) and with times in Gyr: the
//! integrator knows only its own time variable, and a bare "step size underflow at t = 0" does
//! not say which of thousands of orbits to change, or how.

use super::dop853::IntegrationError;
use super::flyby::{Encounter, Geometry};
use crate::subhalo::KickFrame;
use crate::units;

/// An encounter whose perturbed orbit could not be integrated: which subhalo, at which slow
/// angle of the star, and why (`IntegrationError`, its times in Gyr).
#[derive(Clone, Debug, PartialEq)]
pub struct EncounterFailure {
    pub encounter: Encounter,
    /// phi_slow of the unperturbed star at t_enc, rad in [0, 2 pi).
    pub slow_angle: f64,
    /// t_enc, internal time.
    pub encounter_time: f64,
    pub error: IntegrationError,
}

impl std::fmt::Display for EncounterFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let e = &self.encounter;
        let geometry = match e.geometry {
            Geometry::Vertical => "vertical",
            Geometry::InPlane => "in-plane",
        };
        write!(
            f,
            "the orbit of the {geometry} encounter M = {} M_sun, r_s = {} kpc, b = {} kpc, \
             |w| = {:.2} km/s at slow angle {:.4} rad (t_enc = {:.4} Gyr) could not be \
             integrated: {}",
            significant(e.mass),
            significant(e.scale_radius),
            significant(e.impact_parameter),
            e.speed,
            self.slow_angle,
            units::to_gyr(self.encounter_time),
            integration_failure_in_gyr(&self.error)
        )
    }
}

impl std::error::Error for EncounterFailure {}

/// `x` to five significant digits in exponent form without trailing zeros (`1e8`,
/// `1.4678e6`): enough to tell the cells of a grid apart in a message.
pub fn significant(x: f64) -> String {
    if x == 0.0 {
        return "0".to_string();
    }
    let text = format!("{x:.4e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => text,
    }
}

/// `error` in words with its times in Gyr (the integrator knows only the internal unit).
pub fn integration_failure_in_gyr(error: &IntegrationError) -> String {
    let gyr = units::to_gyr;
    match *error {
        IntegrationError::TooManySteps { max_steps, t, .. } => format!(
            "DOP853 took more than {max_steps} steps and stopped at t = {} Gyr",
            significant(gyr(t))
        ),
        IntegrationError::StepTooSmall { t, h: 0.0 } => format!(
            "DOP853's step shrank to zero at t = {} Gyr: the forces are too steep or singular \
             there",
            significant(gyr(t))
        ),
        IntegrationError::StepTooSmall { t, h } => format!(
            "DOP853's step fell to h = {} Gyr at t = {} Gyr, below the 1e-14 t that double \
             precision resolves: the forces change too fast there (too stiff or singular)",
            significant(gyr(h)),
            significant(gyr(t))
        ),
        IntegrationError::NonFinite { t } => {
            format!(
                "the state became non-finite at t = {} Gyr",
                significant(gyr(t))
            )
        }
    }
}

/// Why `measure_response` stopped: the unperturbed star's libration, or one flyby of a cell.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResponseFailure {
    #[error(
        "the unperturbed star's orbit (integrated to measure its libration period) failed: {}",
        integration_failure_in_gyr(.0)
    )]
    Libration(IntegrationError),
    #[error("{0}")]
    Cell(CellFailure),
}

/// One flyby of a cell whose orbits could not be integrated: the cell, the sample, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct CellFailure {
    pub frame: KickFrame,
    pub mass: f64,
    pub scale_radius: f64,
    pub impact_parameter: f64,
    /// |u|, km/s.
    pub speed: f64,
    /// Which of the cell's samples (from 0), and how many it has.
    pub sample: usize,
    pub samples: usize,
    /// t_enc, internal time.
    pub encounter_time: f64,
    /// phi_slow of the unperturbed star at t_enc, rad (None if that orbit failed too).
    pub slow_angle: Option<f64>,
    pub error: IntegrationError,
}

impl std::fmt::Display for CellFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let frame = match self.frame {
            KickFrame::FixedCentre => "inertial",
            KickFrame::GalacticCentre => "Galactic-centre",
        };
        let angle = self
            .slow_angle
            .map_or_else(|| "unknown".to_string(), |a| format!("{a:.4} rad"));
        write!(
            f,
            "flyby {} of {} of the cell M = {} M_sun (r_s = {} kpc), b = {} kpc, u = {:.2} \
             km/s, {frame} frame, slow angle {angle} at t_enc = {:.4} Gyr, could not be \
             integrated: {}",
            self.sample + 1,
            self.samples,
            significant(self.mass),
            significant(self.scale_radius),
            significant(self.impact_parameter),
            self.speed,
            units::to_gyr(self.encounter_time),
            integration_failure_in_gyr(&self.error)
        )
    }
}

impl std::error::Error for CellFailure {}
