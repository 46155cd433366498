//! The scenarios that failed before their bound or fix, as one regression table
//! (`tests/physics/scenario_fuzz.rs`, `reproduced_and_fuzzer_found_...`).

use super::draw::Command;

/// What a fixed scenario must give.
#[derive(Debug)]
pub enum Expect {
    /// Refused, naming this key.
    Refused(&'static str),
    /// Run, every number finite.
    Finite,
}

/// The scenarios that failed before their bound or fix (the reproductions of the bounds in
/// `erasure::scenario::bounds` and `report::kick_response::MIN_RESOLVED_IMPULSE`, and the
/// fuzzer's findings), each with what it must give now. A scan case varies its first key over
/// the first value and `then`.
/// One regression: the command, the keys set (`--set` syntax), for a scan the varied first
/// key's second value, and what must happen.
pub type Regression = (
    Command,
    &'static [(&'static str, &'static str)],
    Option<&'static str>,
    Expect,
);

pub const REGRESSIONS: &[Regression] = {
    use Command::*;
    use Expect::*;
    const ALPHA: &str = "subhaloes.einasto_alpha";
    const R_M2: &str = "subhaloes.einasto_r_minus2_over_r200";
    &[
        // the incomplete gamma function panicked
        (Analytic, &[(ALPHA, "4000")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e4")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e308")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-308")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-310")], None, Refused(ALPHA)),
        (Analytic, &[(ALPHA, "1e-320")], None, Refused(ALPHA)),
        (Run, &[(ALPHA, "4000")], None, Refused(ALPHA)),
        (Scan, &[(ALPHA, "0.678")], Some("4000"), Refused(ALPHA)),
        (Analytic, &[(R_M2, "1e-310")], None, Refused(R_M2)),
        (Analytic, &[(R_M2, "5e-324")], None, Refused(R_M2)),
        (
            Analytic,
            &[(R_M2, "1.7976931348623157e308")],
            None,
            Refused(R_M2),
        ),
        // the edges of the new ranges run
        (Analytic, &[(ALPHA, "0.02")], None, Finite),
        (Analytic, &[(ALPHA, "100")], None, Finite),
        // a top hat out to r_-2 = 0.21 kpc, inside r_res: P(r_res) = 0, refused by limits
        (
            Analytic,
            &[(ALPHA, "100"), (R_M2, "1e-3")],
            None,
            Refused(ALPHA),
        ),
        (Analytic, &[(ALPHA, "100"), (R_M2, "1e3")], None, Finite),
        (Analytic, &[(ALPHA, "0.02"), (R_M2, "1e-3")], None, Finite),
        // NaN fit tables, epsilon 0 and tau_lib inf
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e-300")],
            None,
            Refused("bar.ferrers_semi_major_axis_kpc"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e300")],
            None,
            Refused("bar.ferrers_semi_major_axis_kpc"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_axis_ratio_z", "1e-300")],
            None,
            Refused("bar.ferrers_axis_ratio_z"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e-320")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e300")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.strength", "1e-320")],
            None,
            Refused("bar.strength"),
        ),
        (
            Analytic,
            &[("bar.ferrers_mass_msun", "1e-320")],
            None,
            Refused("bar.ferrers_mass_msun"),
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e-3")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_semi_major_axis_kpc", "1e3")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e3")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_mass_msun", "1e13")],
            None,
            Finite,
        ),
        (
            FerrersFit,
            &[("bar.ferrers_axis_ratio_z", "0.01")],
            None,
            Finite,
        ),
        (Analytic, &[("bar.strength", "1e-6")], None, Finite),
        // R = inf, gamma NaN +- -inf
        (
            KickResponse,
            &[("kick_response.mass_min_msun", "1e-300")],
            None,
            Refused("kick_response.mass_min_msun"),
        ),
        (
            KickResponse,
            &[("kick_response.impact_parameter_min_kpc", "1e-300")],
            None,
            Refused("kick_response.impact_parameter_min_kpc"),
        ),
        // |u| = inf
        (
            Flyby,
            &[("flyby.subhalo_speed_km_s", "1e300")],
            None,
            Refused("flyby.subhalo_speed_km_s"),
        ),
        (
            Flyby,
            &[("flyby.subhalo_speed_km_s", "299792")],
            None,
            Finite,
        ),
        // Delta = inf, pred lib NaN; strong NaN per star per Myr; no encounters, NaN kurtosis
        (
            Run,
            &[("bar.strength", "1e-320")],
            None,
            Refused("bar.strength"),
        ),
        (
            Run,
            &[
                ("ensemble.sampler", "\"hybrid\""),
                ("ensemble.weak_kick_limit", "1e-320"),
            ],
            None,
            Refused("ensemble.weak_kick_limit"),
        ),
        (
            Run,
            &[("ensemble.duration_gyr", "1e-320")],
            None,
            Refused("ensemble.duration_gyr"),
        ),
        (
            Scan,
            &[("ensemble.duration_gyr", "0.02")],
            Some("1e-320"),
            Refused("ensemble.duration_gyr"),
        ),
        // found by the fuzzer: the tidal D_II underflowed to 0 (shares NaN, t_diff inf)
        (
            Analytic,
            &[
                ("resonance.n_phi", "1"),
                ("subhaloes.star_speed_km_s", "5e-324"),
                ("subhaloes.host_r200_kpc", "1.100564366864746e94"),
            ],
            None,
            Refused("subhaloes.host_r200_kpc"),
        ),
        // found by the fuzzer: the taper's z / z_b^2 overflowed, the orbit integration failed
        (
            KickResponse,
            &[("bar.vertical_taper_kpc", "2.2250738585072014e-308")],
            None,
            Refused("bar.vertical_taper_kpc"),
        ),
        (Flyby, &[("bar.vertical_taper_kpc", "0.01")], None, Finite),
        // found by the fuzzer's long run: the speed sampler's mixture sum overflowed at
        // (v_*/sigma)^2 > 709 and building it never ended (the run hung)
        (
            Run,
            &[("subhaloes.velocity_dispersion_km_s", "8")],
            None,
            Refused("subhaloes.velocity_dispersion_km_s"),
        ),
        (
            Run,
            &[("subhaloes.velocity_dispersion_km_s", "9.5")],
            None,
            Finite,
        ),
        // found by the long run: a speed offset of 1e308 km/s failed the orbit integration
        (
            Flyby,
            &[("flyby.speed_offset_km_s", "1e308")],
            None,
            Refused("flyby.speed_offset_km_s"),
        ),
        (
            KickResponse,
            &[("kick_response.speed_offset_km_s", "2.552982076462033e36")],
            None,
            Refused("kick_response.speed_offset_km_s"),
        ),
        // found by the long run: the speed-ratio refusal must name the star speed it cites
        (
            Run,
            &[("subhaloes.star_speed_km_s", "136466.1716750415")],
            None,
            Refused("subhaloes.star_speed_km_s"),
        ),
        // found by the fuzzer: refusals that named a key the case had not set
        (
            KickResponse,
            &[("galaxy.core_radius_kpc", "1e100")],
            None,
            Refused("galaxy.core_radius_kpc"),
        ),
        (
            Analytic,
            &[
                ("galaxy.circular_velocity_km_s", "83064.95746441548"),
                ("bar.scale_length_kpc", "1e-310"),
            ],
            None,
            Refused("galaxy.circular_velocity_km_s"),
        ),
        (
            KickResponse,
            &[("subhaloes.scale_radius_at_1e8_kpc", "1e-320")],
            None,
            Refused("subhaloes.scale_radius_at_1e8_kpc"),
        ),
        (
            Flyby,
            &[("bar.ferrers_axis_ratio_y", "0.010000000000000002")],
            None,
            Refused("bar.ferrers_axis_ratio_y"),
        ),
        // D_II(<M_max) and t_diff finite, but t_diff(<1e6 M_sun) of the cumulative table
        // infinite (found by the long fuzz run, seed 7)
        (
            Analytic,
            &[("subhaloes.mass_function_amplitude_per_msun", "2.2e-308")],
            None,
            Refused("subhaloes.mass_function_amplitude_per_msun"),
        ),
        // a speed bound named sigma, at its default, when v0 (and so v_* = v_c(r_res)) was set
        (
            FerrersFit,
            &[("galaxy.circular_velocity_km_s", "299792.4579999999")],
            None,
            Refused("galaxy.circular_velocity_km_s"),
        ),
        // the same scale through the density stays finite on every row (t_diff(<1e6) ~ 2e306 Gyr)
        (
            Analytic,
            &[("subhaloes.density_scale", "1e-300")],
            None,
            Finite,
        ),
    ]
};
