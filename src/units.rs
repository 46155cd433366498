//! The one internal unit system: length kpc, velocity km/s, mass M_sun.
//!
//! The derived time unit is 1 kpc/(km/s) = 977.792 Myr, so a pattern speed in km/s/kpc is
//! already internal. Actions are kpc km/s. Only the scenario loader and the writers convert;
//! every factor they use lives here and is built from defining values (docs/design.md section 1).

/// Metres in one kiloparsec (IAU 2015 B2 parsec, exact by definition of the au and the parsec:
/// 3.0856775814913673e19 m, which is also the nearest f64).
pub const METRES_PER_KPC: f64 = 3.085_677_581_491_367e19;

/// Nominal solar mass parameter GM_sun in m^3 s^-2 (IAU 2015 Resolution B3).
pub const GM_SUN_M3_S2: f64 = 1.327_124_4e20;

/// Seconds in one Julian year (365.25 d of 86 400 s).
pub const SECONDS_PER_YEAR: f64 = 365.25 * 86_400.0;

/// Gravitational constant in kpc (km/s)^2 / M_sun: GM_sun / (1 kpc in m) / (1e3 m/km)^2.
pub const G: f64 = GM_SUN_M3_S2 / METRES_PER_KPC / 1.0e6;

/// One internal time unit, 1 kpc/(km/s), in seconds.
pub const SECONDS_PER_TIME_UNIT: f64 = METRES_PER_KPC / 1.0e3;

/// One internal time unit in Gyr (0.977792...).
pub const GYR_PER_TIME_UNIT: f64 = SECONDS_PER_TIME_UNIT / (1.0e9 * SECONDS_PER_YEAR);

/// One internal time unit in Myr.
pub const MYR_PER_TIME_UNIT: f64 = GYR_PER_TIME_UNIT * 1.0e3;

/// Convert a duration in Gyr to internal time units.
pub fn from_gyr(t_gyr: f64) -> f64 {
    t_gyr / GYR_PER_TIME_UNIT
}

/// Convert a duration in internal time units to Gyr.
pub fn to_gyr(t: f64) -> f64 {
    t * GYR_PER_TIME_UNIT
}

/// Convert a duration in Myr to internal time units.
pub fn from_myr(t_myr: f64) -> f64 {
    t_myr / MYR_PER_TIME_UNIT
}

/// Convert a rate per internal time unit to a rate per Myr.
pub fn per_time_unit_to_per_myr(rate: f64) -> f64 {
    rate / MYR_PER_TIME_UNIT
}

/// Convert a rate per internal time unit to a rate per Gyr
/// (e.g. a diffusion coefficient in kpc^2 (km/s)^2 per time unit to per Gyr).
pub fn per_time_unit_to_per_gyr(rate: f64) -> f64 {
    rate / GYR_PER_TIME_UNIT
}

/// Convert a rate per Gyr to a rate per internal time unit.
pub fn per_gyr_to_per_time_unit(rate_per_gyr: f64) -> f64 {
    rate_per_gyr * GYR_PER_TIME_UNIT
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravitational_constant_matches_design_value() {
        // docs/design.md section 1 quotes G = 4.300917270e-6 kpc (km/s)^2 / M_sun.
        assert!((G / 4.300_917_270e-6 - 1.0).abs() < 1e-9, "G = {G:e}");
    }

    #[test]
    fn time_unit_is_977_792_myr() {
        assert!(
            (MYR_PER_TIME_UNIT - 977.792).abs() < 1e-3,
            "{MYR_PER_TIME_UNIT}"
        );
        assert!((to_gyr(from_gyr(8.0)) - 8.0).abs() < 1e-12);
    }
}
