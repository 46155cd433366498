//! The `[flyby]` section (test-particle flybys, `erasure flyby`, `flyby-grid`, `flyby-map`;
//! docs/design.md 2.6).
//!
//! The subhalo profile and its r_s(M) relation come from `[subhaloes]`; the bar from `[bar]`.

use super::error::{KeyError, non_negative, positive, shortened};
use crate::orbit::flyby::Geometry;
use crate::subhalo::KickFrame;
use crate::units;
use serde::{Deserialize, Serialize};

/// Raw `[flyby]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawFlyby {
    /// One flyby (`erasure flyby`): subhalo mass, impact parameter and Galactic-frame speed |w|.
    pub subhalo_mass_msun: Option<f64>,
    pub impact_parameter_kpc: Option<f64>,
    pub subhalo_speed_km_s: Option<f64>,
    /// "vertical" (w along z) or "in_plane" (w along the star's velocity).
    pub geometry: Option<String>,
    /// "inertial" (the Galactic centre fixed) or "galactic_centre" (the star feels the subhalo's
    /// acceleration minus the subhalo's acceleration at the centre).
    pub frame: Option<String>,
    /// Closest approach of the first slow angle.
    pub encounter_time_gyr: Option<f64>,
    /// dv: the star starts with speed v_c(r_res) + dv.
    pub speed_offset_km_s: Option<f64>,
    /// Encounter phases spread over one libration period (1: exactly at encounter_time_gyr).
    pub slow_angles: Option<u64>,
    /// Delays after closest approach at which Delta L_z is measured.
    pub delays_gyr: Option<Vec<f64>>,
    pub duration_gyr: Option<f64>,
    /// rtol = atol of DOP853.
    pub tolerance: Option<f64>,
    /// The delay at which Delta I / (2 Delta I_half) is reported and the map is drawn (paper: 0.025).
    pub reference_delay_gyr: Option<f64>,
    /// The (M, b, |w|) grid of `erasure flyby-grid` (paper: 6 x 40 x 40 over 1e5..1e10 M_sun,
    /// b in [0, 10] kpc, |w| in [0, 500] km/s; masses log-spaced, b and |w| linear, ends included).
    pub grid_masses: Option<u64>,
    pub grid_mass_min_msun: Option<f64>,
    pub grid_mass_max_msun: Option<f64>,
    pub grid_impact_parameters: Option<u64>,
    pub grid_impact_parameter_max_kpc: Option<f64>,
    pub grid_speeds: Option<u64>,
    pub grid_speed_max_km_s: Option<f64>,
    /// Slow angles per grid point (the single flyby uses `slow_angles`).
    pub grid_slow_angles: Option<u64>,
    /// The (M, r_s) map of `erasure flyby-map`, at b = map_impact_parameter_over_scale_radius x r_s
    /// (paper: 1) and the flyby's |w| and geometry; masses and r_s log-spaced.
    pub map_masses: Option<u64>,
    pub map_mass_min_msun: Option<f64>,
    pub map_mass_max_msun: Option<f64>,
    pub map_scale_radii: Option<u64>,
    pub map_scale_radius_min_kpc: Option<f64>,
    pub map_scale_radius_max_kpc: Option<f64>,
    pub map_impact_parameter_over_scale_radius: Option<f64>,
}

/// The grid of `flyby-grid`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct FlybyGridConfig {
    pub masses: usize,
    pub mass_min: f64,
    pub mass_max: f64,
    pub impact_parameters: usize,
    pub impact_parameter_max: f64,
    pub speeds: usize,
    pub speed_max: f64,
    pub slow_angles: usize,
}

/// The map of `flyby-map`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct FlybyMapConfig {
    pub masses: usize,
    pub mass_min: f64,
    pub mass_max: f64,
    pub scale_radii: usize,
    pub scale_radius_min: f64,
    pub scale_radius_max: f64,
    pub impact_parameter_over_scale_radius: f64,
}

/// Validated `[flyby]`, internal units (times kpc/(km/s)).
#[derive(Clone, Debug, PartialEq)]
pub struct FlybyConfig {
    pub subhalo_mass: f64,
    pub impact_parameter: f64,
    pub subhalo_speed: f64,
    pub geometry: Geometry,
    pub frame: KickFrame,
    pub encounter_time: f64,
    pub speed_offset: f64,
    pub slow_angles: usize,
    pub delays: Vec<f64>,
    pub duration: f64,
    pub tolerance: f64,
    pub reference_delay: f64,
    pub grid: FlybyGridConfig,
    pub map: FlybyMapConfig,
}

/// The longest flyby orbit, Gyr (see `resolve`).
pub const MAX_DURATION_GYR: f64 = 100.0;

/// The most delays a flyby may measure at (the paper uses 6).
pub const MAX_DELAYS: usize = 100;

/// The paper's delays (`sec:comparison_results`), Gyr.
pub const PAPER_DELAYS_GYR: [f64; 6] = [0.0, 0.01, 0.025, 0.05, 0.1, 0.2];

fn count(key: &str, value: u64, min: u64) -> Result<usize, KeyError> {
    if value >= min && value <= 100_000 {
        Ok(value as usize)
    } else {
        Err(KeyError::new(
            key,
            value,
            format!("an integer in [{min}, 100000]"),
        ))
    }
}

impl RawFlyby {
    /// Fill defaults; the result is what `resolve` validates and what outputs record.
    pub fn with_defaults(&self) -> RawFlyby {
        RawFlyby {
            subhalo_mass_msun: Some(self.subhalo_mass_msun.unwrap_or(1e8)),
            impact_parameter_kpc: Some(self.impact_parameter_kpc.unwrap_or(1.62)),
            subhalo_speed_km_s: Some(self.subhalo_speed_km_s.unwrap_or(200.0)),
            geometry: Some(self.geometry.clone().unwrap_or_else(|| "vertical".into())),
            frame: Some(self.frame.clone().unwrap_or_else(|| "inertial".into())),
            encounter_time_gyr: Some(self.encounter_time_gyr.unwrap_or(2.0)),
            speed_offset_km_s: Some(self.speed_offset_km_s.unwrap_or(10.0)),
            slow_angles: Some(self.slow_angles.unwrap_or(8)),
            delays_gyr: Some(
                self.delays_gyr
                    .clone()
                    .unwrap_or_else(|| PAPER_DELAYS_GYR.to_vec()),
            ),
            duration_gyr: Some(self.duration_gyr.unwrap_or(8.0)),
            tolerance: Some(self.tolerance.unwrap_or(1e-12)),
            reference_delay_gyr: Some(self.reference_delay_gyr.unwrap_or(0.025)),
            grid_masses: Some(self.grid_masses.unwrap_or(6)),
            grid_mass_min_msun: Some(self.grid_mass_min_msun.unwrap_or(1e5)),
            grid_mass_max_msun: Some(self.grid_mass_max_msun.unwrap_or(1e10)),
            grid_impact_parameters: Some(self.grid_impact_parameters.unwrap_or(40)),
            grid_impact_parameter_max_kpc: Some(self.grid_impact_parameter_max_kpc.unwrap_or(10.0)),
            grid_speeds: Some(self.grid_speeds.unwrap_or(40)),
            grid_speed_max_km_s: Some(self.grid_speed_max_km_s.unwrap_or(500.0)),
            grid_slow_angles: Some(self.grid_slow_angles.unwrap_or(4)),
            map_masses: Some(self.map_masses.unwrap_or(24)),
            map_mass_min_msun: Some(self.map_mass_min_msun.unwrap_or(1e6)),
            map_mass_max_msun: Some(self.map_mass_max_msun.unwrap_or(1e10)),
            map_scale_radii: Some(self.map_scale_radii.unwrap_or(24)),
            map_scale_radius_min_kpc: Some(self.map_scale_radius_min_kpc.unwrap_or(0.01)),
            map_scale_radius_max_kpc: Some(self.map_scale_radius_max_kpc.unwrap_or(10.0)),
            map_impact_parameter_over_scale_radius: Some(
                self.map_impact_parameter_over_scale_radius.unwrap_or(1.0),
            ),
        }
    }

    /// Validate (call on `with_defaults()`'s result; it fills defaults itself too).
    pub fn resolve(&self) -> Result<FlybyConfig, KeyError> {
        let d = self.with_defaults();
        let get = |v: Option<f64>| v.unwrap_or_default();
        let geometry = match d.geometry.as_deref().unwrap_or_default() {
            "vertical" => Geometry::Vertical,
            "in_plane" => Geometry::InPlane,
            other => {
                return Err(KeyError::new(
                    "flyby.geometry",
                    format!("{other:?}"),
                    "\"vertical\" or \"in_plane\"",
                ));
            }
        };
        let frame_text = d.frame.as_deref().unwrap_or_default();
        let frame = KickFrame::from_frame_str(frame_text).ok_or_else(|| {
            KeyError::new(
                "flyby.frame",
                format!("{frame_text:?}"),
                "\"inertial\" or \"galactic_centre\"",
            )
        })?;
        let duration = positive("flyby.duration_gyr", get(d.duration_gyr))?;
        // The orbit's cost grows with its length; 100 Gyr is seven Hubble times.
        if duration > MAX_DURATION_GYR {
            return Err(KeyError::new(
                "flyby.duration_gyr",
                duration,
                format!("a finite number in (0, {MAX_DURATION_GYR}] Gyr"),
            ));
        }
        let encounter = non_negative("flyby.encounter_time_gyr", get(d.encounter_time_gyr))?;
        if encounter >= duration {
            return Err(KeyError::new(
                "flyby.encounter_time_gyr",
                encounter,
                format!("a time before the end of the run, duration_gyr = {duration}"),
            ));
        }
        let delays = d.delays_gyr.clone().unwrap_or_default();
        if delays.is_empty()
            || delays.len() > MAX_DELAYS
            || delays.iter().any(|t| !(t.is_finite() && *t >= 0.0))
        {
            return Err(KeyError::new(
                "flyby.delays_gyr",
                format!("{delays:?}"),
                format!("a list of 1 to {MAX_DELAYS} finite times >= 0"),
            ));
        }
        // `erasure flyby` reports Delta I / (2 Delta I_half) at the reference delay among the
        // delays it measures, and flyby-map draws its map there: a reference delay that is not
        // measured would be replaced by the nearest measured one without a word.
        let reference_delay =
            non_negative("flyby.reference_delay_gyr", get(d.reference_delay_gyr))?;
        if !delays.contains(&reference_delay) {
            return Err(KeyError::new(
                "flyby.reference_delay_gyr",
                reference_delay,
                format!(
                    "one of flyby.delays_gyr = {} Gyr (the delays at which Delta L_z is \
                     measured; Delta I / (2 Delta I_half) is reported at one of them): add it \
                     to flyby.delays_gyr or choose one of them",
                    shortened(&format!("{delays:?}"))
                ),
            ));
        }
        let tolerance = get(d.tolerance);
        if !(tolerance.is_finite() && (1e-15..=1e-3).contains(&tolerance)) {
            return Err(KeyError::new(
                "flyby.tolerance",
                tolerance,
                "a number in [1e-15, 1e-3]",
            ));
        }
        let mass_range = |kmin: &str, kmax: &str, lo: Option<f64>, hi: Option<f64>| {
            let lo = positive(kmin, get(lo))?;
            let hi = positive(kmax, get(hi))?;
            if hi < lo {
                return Err(KeyError::new(kmax, hi, format!("a value >= {kmin} = {lo}")));
            }
            Ok((lo, hi))
        };
        let (gm_lo, gm_hi) = mass_range(
            "flyby.grid_mass_min_msun",
            "flyby.grid_mass_max_msun",
            d.grid_mass_min_msun,
            d.grid_mass_max_msun,
        )?;
        let (mm_lo, mm_hi) = mass_range(
            "flyby.map_mass_min_msun",
            "flyby.map_mass_max_msun",
            d.map_mass_min_msun,
            d.map_mass_max_msun,
        )?;
        let (rs_lo, rs_hi) = mass_range(
            "flyby.map_scale_radius_min_kpc",
            "flyby.map_scale_radius_max_kpc",
            d.map_scale_radius_min_kpc,
            d.map_scale_radius_max_kpc,
        )?;
        Ok(FlybyConfig {
            subhalo_mass: positive("flyby.subhalo_mass_msun", get(d.subhalo_mass_msun))?,
            impact_parameter: non_negative(
                "flyby.impact_parameter_kpc",
                get(d.impact_parameter_kpc),
            )?,
            subhalo_speed: super::bounds::speed(
                "flyby.subhalo_speed_km_s",
                get(d.subhalo_speed_km_s),
                false,
            )?,
            geometry,
            frame,
            encounter_time: units::from_gyr(encounter),
            speed_offset: super::bounds::speed_offset(
                "flyby.speed_offset_km_s",
                get(d.speed_offset_km_s),
            )?,
            slow_angles: count("flyby.slow_angles", d.slow_angles.unwrap_or_default(), 1)?,
            delays: delays.iter().map(|&t| units::from_gyr(t)).collect(),
            duration: units::from_gyr(duration),
            tolerance,
            reference_delay: units::from_gyr(reference_delay),
            grid: FlybyGridConfig {
                masses: count("flyby.grid_masses", d.grid_masses.unwrap_or_default(), 1)?,
                mass_min: gm_lo,
                mass_max: gm_hi,
                impact_parameters: count(
                    "flyby.grid_impact_parameters",
                    d.grid_impact_parameters.unwrap_or_default(),
                    1,
                )?,
                impact_parameter_max: positive(
                    "flyby.grid_impact_parameter_max_kpc",
                    get(d.grid_impact_parameter_max_kpc),
                )?,
                speeds: count("flyby.grid_speeds", d.grid_speeds.unwrap_or_default(), 1)?,
                speed_max: super::bounds::speed(
                    "flyby.grid_speed_max_km_s",
                    get(d.grid_speed_max_km_s),
                    true,
                )?,
                slow_angles: count(
                    "flyby.grid_slow_angles",
                    d.grid_slow_angles.unwrap_or_default(),
                    1,
                )?,
            },
            map: FlybyMapConfig {
                masses: count("flyby.map_masses", d.map_masses.unwrap_or_default(), 1)?,
                mass_min: mm_lo,
                mass_max: mm_hi,
                scale_radii: count(
                    "flyby.map_scale_radii",
                    d.map_scale_radii.unwrap_or_default(),
                    1,
                )?,
                scale_radius_min: rs_lo,
                scale_radius_max: rs_hi,
                impact_parameter_over_scale_radius: non_negative(
                    "flyby.map_impact_parameter_over_scale_radius",
                    get(d.map_impact_parameter_over_scale_radius),
                )?,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_to_the_paper_set_up() {
        let c = RawFlyby::default().resolve().unwrap();
        assert_eq!(c.delays.len(), 6);
        assert_eq!(
            (c.grid.masses, c.grid.impact_parameters, c.grid.speeds),
            (6, 40, 40)
        );
        assert!((units::to_gyr(c.duration) - 8.0).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_their_key() {
        let raw = RawFlyby {
            geometry: Some("diagonal".into()),
            ..Default::default()
        };
        assert_eq!(raw.resolve().unwrap_err().key, "flyby.geometry");
        let raw = RawFlyby {
            encounter_time_gyr: Some(9.0),
            ..Default::default()
        };
        assert_eq!(raw.resolve().unwrap_err().key, "flyby.encounter_time_gyr");
        let raw = RawFlyby {
            delays_gyr: Some(vec![0.0, -1.0]),
            ..Default::default()
        };
        assert_eq!(raw.resolve().unwrap_err().key, "flyby.delays_gyr");
    }
}
