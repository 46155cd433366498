//! Bounds on single keys beyond their sign, each with its reason. A bound is **physical** when
//! no researcher would want a value beyond it (with margins of orders of magnitude around
//! every observed or simulated value), **numerical** when it is where a computation leaves
//! double precision or its quadrature's accuracy; the refusal says which, and this module says
//! where the number comes from. Each was found, or confirmed, by the scenario fuzzer
//! (`tests/physics/scenario_fuzz.rs`): inside these bounds every command's output is finite.
//! Bounds that need several keys at once are in `limits`.

use super::error::KeyError;

/// c, km/s: every speed key (v0, v_*, sigma, |w|, the flyby grid's |w|) is below it. Physical:
/// the kicks are Newtonian impulses (no relativistic correction), which needs v << c; the
/// Galaxy's escape speed is ~550 km/s. Beyond ~1e154 km/s, |u|^2 overflows (`flyby` printed
/// |u| = inf for `subhalo_speed_km_s = 1e300`).
pub const SPEED_OF_LIGHT_KM_S: f64 = 299_792.458;

/// The smallest `bar.strength` A. Physical: tau_lib grows as A^(-1/2) (eq. `eq:omega_lib`),
/// from 0.88 Gyr at the fiducial A = 0.02 to 124 Gyr, nine Hubble times, at 1e-6 (29 times
/// longer again with `normalisation = "as_printed"`): a weaker bar traps no star that
/// librates within the age of the Universe. t_diff grows as A and Delta = (4/pi) tau_lib /
/// t_diff as A^(-3/2), so below A ~ 3e-209 Delta overflowed (`run` printed Delta = inf and a
/// NaN J Fokker-Planck prediction at A = 1e-320).
pub const BAR_STRENGTH_MIN: f64 = 1e-6;

/// `bar.ferrers_mass_msun`, M_sun. Physical: barred galaxies' bars are ~1e7-1e11 M_sun; the
/// range runs from 1e3, light enough for the limit of a vanishing bar (a monopole shift of
/// r_res by G M / v0^2 ~ 1e-7 kpc), to 1e13, above a whole Milky Way (6e10). Outside, the
/// bar's force leaves double precision: at 1e-320 its epsilon was 0 and tau_lib infinite; at
/// 1e300 the fit's squared residuals (forces ~ G M / R^2 ~ 1e293 (km/s)^2/kpc) overflowed
/// and its table was NaN.
pub const FERRERS_MASS_RANGE: (f64, f64) = (1e3, 1e13);

/// `bar.ferrers_semi_major_axis_kpc`, kpc. Physical: nuclear bars are ~0.1-1 kpc, the longest
/// bars ~20 kpc; 1 pc to 1 Mpc leaves three decades each side. Outside, a^3 in the central
/// density 105 M / (32 pi a^3 (b/a)(c/a)) leaves double precision (the fit was NaN at 1e-300
/// and 1e300).
pub const FERRERS_AXIS_RANGE: (f64, f64) = (1e-3, 1e3);

/// The smallest Ferrers axis ratio c/a (and so b/a > c/a). Physical: bars are 0.1-0.5 times as
/// thick as long; c/a = 0.01 is a 35-pc-thick bar of the fiducial length, ten times thinner
/// than the stellar disc. Numerical too: the shell integrals' Gauss-Legendre rule
/// (`orbit::ferrers`) has its nearest singularity at s = i sqrt(A/d_1) ~ i c/a, so its
/// accuracy falls as c/a does; at c/a = 1e-300, a3^2 underflowed and the force was NaN.
pub const FERRERS_AXIS_RATIO_MIN: f64 = 0.01;

/// `subhaloes.einasto_alpha`. Physical: measured Einasto shapes are 0.1-1 (0.678 for the
/// Aquarius subhaloes, 0.15-0.2 for dark-matter haloes); 0.02 to 100 is a cusp far steeper
/// than any halo to a top hat. Numerical at the low end: the normalisation takes
/// Gamma(3/alpha) (overflows for 3/alpha > 171.6, alpha < 0.0175) and (alpha/2)^(3/alpha)
/// (underflows for alpha < 0.0195). At the high end: with r_-2/r200 in
/// [`EINASTO_R_MINUS2_RANGE`], y(r200) = (2/alpha)(r200/r_-2)^alpha stays within
/// [2e-302, 1e300] for alpha <= 100 (at alpha = 4000 it overflowed and the incomplete gamma
/// function panicked).
pub const EINASTO_ALPHA_RANGE: (f64, f64) = (0.02, 100.0);

/// `subhaloes.einasto_r_minus2_over_r200` (1/c, c the concentration of the subhalo
/// distribution). Physical: measured c are ~1-30; 1e-3 to 1e3 leaves two decades each side and
/// keeps y(r200) finite and normal (see [`EINASTO_ALPHA_RANGE`]); at 1e-310 it panicked.
pub const EINASTO_R_MINUS2_RANGE: (f64, f64) = (1e-3, 1e3);

/// `bar.vertical_taper_kpc` z_b, kpc. Physical: a bar's vertical scale is 0.1-1 kpc; 10 pc to
/// 100 kpc leaves a decade and two. Numerical below: the taper's force carries z / z_b^2,
/// which overflowed for z_b = 2e-308 (the orbit integration failed with a step-size underflow).
pub const VERTICAL_TAPER_RANGE: (f64, f64) = (1e-2, 1e2);

/// `subhaloes.host_r200_kpc`, kpc. Physical: r200 is ~30 kpc for a dwarf galaxy, ~210 kpc for
/// the Milky Way, ~2 Mpc for a galaxy cluster. Outside [1, 1e4] kpc the Einasto normalisation
/// 1 / (r_-2^3 ...) made P(r_res) so small that D_II passed its check (finite, > 0, 2e-277
/// at r200 = 1e94 kpc) while the tidal D_II underflowed to 0 (its shares by impact parameter
/// were 0/0 and its t_diff infinite).
pub const HOST_R200_RANGE: (f64, f64) = (1.0, 1e4);

/// The shortest `ensemble.duration_gyr`: 1 kyr. Physical: a fiducial star meets ~2 subhaloes
/// per kyr and its libration takes 0.88 Gyr, so a shorter run measures nothing (at 1e-320 Gyr
/// there were no encounters, the pendulum did not move, and the kurtosis and the scan's
/// summary datasets were NaN). Refused rather than computed, because every statistic of such
/// a run is 0/0.
pub const DURATION_MIN_GYR: f64 = 1e-6;

/// The smallest `ensemble.weak_kick_limit`, L / Delta I_half. Numerical: the hybrid's all-weak
/// speed u0(M) = K M h_max / L overflowed for L ~ 1e-320 (the strong rate was NaN). Nothing
/// useful is refused: the fiducial hybrid's strong rate, measured, is 0.060 per star per Myr at
/// the default 0.02, 14 at 1e-4 and 785 at 1e-6, of the 1833 encounters the exact sampler
/// draws, so at 1e-6 the hybrid is no cheaper than `sampler = "exact"`, the same process.
pub const WEAK_KICK_LIMIT_MIN: f64 = 1e-6;

/// `value` within [lo, hi], else an error naming `key`, the range in `unit`, and `why`.
pub fn within(
    key: &str,
    value: f64,
    (lo, hi): (f64, f64),
    unit: &str,
    why: &str,
) -> Result<f64, KeyError> {
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(KeyError::new(
            key,
            value,
            format!("a number in [{lo:e}, {hi:e}]{unit} ({why})"),
        ))
    }
}

/// A speed key: finite, >= 0 (> 0 if `positive`) and below [`SPEED_OF_LIGHT_KM_S`].
pub fn speed(key: &str, value: f64, positive: bool) -> Result<f64, KeyError> {
    let ok = if positive { value > 0.0 } else { value >= 0.0 };
    if ok && value < SPEED_OF_LIGHT_KM_S {
        Ok(value)
    } else {
        Err(KeyError::new(
            key,
            value,
            format!(
                "a speed in {}0, {SPEED_OF_LIGHT_KM_S}) km/s (physical: below the speed of \
                 light, as the Newtonian impulse needs)",
                if positive { "(" } else { "[" }
            ),
        ))
    }
}

/// A star's speed offset dv from v_c (`flyby`, `kick_response`): |dv| below
/// [`SPEED_OF_LIGHT_KM_S`], as every speed (at dv = 1e308 the orbit integration failed with a
/// step-size underflow).
pub fn speed_offset(key: &str, value: f64) -> Result<f64, KeyError> {
    if value.abs() < SPEED_OF_LIGHT_KM_S {
        Ok(value)
    } else {
        Err(KeyError::new(
            key,
            value,
            format!(
                "a speed in (-{SPEED_OF_LIGHT_KM_S}, {SPEED_OF_LIGHT_KM_S}) km/s (physical: \
                 below the speed of light, as the Newtonian orbit needs)"
            ),
        ))
    }
}
