//! Every kind of bad scenario input is refused with a message that names the file, the key, the
//! value and what is allowed. Each test feeds one bad key to `scenario::parse`
//! and checks all four parts of the message.

use erasure::scenario::{ScenarioError, parse};

const FILE: &str = "scenarios/bad_input.toml";

/// The error for `text`, as the command line prints it.
fn message(text: &str) -> String {
    match parse(text, FILE) {
        Ok(_) => panic!("accepted a bad scenario:\n{text}"),
        Err(error) => error.to_string(),
    }
}

/// Assert the message names the file and contains every one of `parts` (key, value, allowed).
fn assert_names(text: &str, parts: &[&str]) {
    let message = message(text);
    assert!(message.contains(FILE), "no file name in: {message}");
    for part in parts {
        assert!(message.contains(part), "`{part}` missing from: {message}");
    }
}

#[test]
fn unknown_top_level_key_is_refused_with_the_keys_allowed() {
    assert_names(
        "colour = \"blue\"\n",
        &["`colour`", "\"blue\"", "seed", "subhaloes"],
    );
}

#[test]
fn unknown_key_in_a_section_is_refused_with_the_keys_allowed() {
    assert_names(
        "[galaxy]\ncircular_velocity = 230\n",
        &[
            "galaxy.circular_velocity",
            "230",
            "circular_velocity_km_s",
            "core_radius_kpc",
        ],
    );
}

#[test]
fn unknown_section_is_refused() {
    assert_names("[halo]\nv0 = 230\n", &["halo", "galaxy", "subhaloes"]);
}

#[test]
fn wrong_type_is_refused_with_the_type_expected() {
    assert_names(
        "[galaxy]\ncircular_velocity_km_s = \"fast\"\n",
        &["galaxy.circular_velocity_km_s", "\"fast\"", "a number"],
    );
    assert_names("seed = -1\n", &["`seed`", "-1", "an integer >= 0"]);
    assert_names(
        "[resonance]\nn_phi = 2.5\n",
        &["resonance.n_phi", "2.5", "an integer"],
    );
}

#[test]
fn not_a_number_is_refused() {
    assert_names(
        "[bar]\nstrength = nan\n",
        &["bar.strength", "NaN", "finite number in [1e-6, 1)"],
    );
}

#[test]
fn infinity_is_refused() {
    assert_names(
        "[subhaloes]\nmass_max_msun = inf\n",
        &["subhaloes.mass_max_msun", "inf", "finite number > 0"],
    );
}

#[test]
fn negative_or_zero_masses_are_refused() {
    assert_names(
        "[subhaloes]\nmass_min_msun = -1e5\n",
        &["subhaloes.mass_min_msun", "-100000", "finite number > 0"],
    );
    assert_names(
        "[bar]\nferrers_mass_msun = 0.0\n",
        &["bar.ferrers_mass_msun", "0", "[1e3, 1e13] M_sun"],
    );
}

#[test]
fn negative_or_zero_radii_are_refused() {
    assert_names(
        "[bar]\nscale_length_kpc = 0.0\n",
        &["bar.scale_length_kpc", "0", "finite number > 0"],
    );
    assert_names(
        "[galaxy]\ncore_radius_kpc = -0.1\n",
        &["galaxy.core_radius_kpc", "-0.1", "finite number >= 0"],
    );
    assert_names(
        "[subhaloes]\nmax_impact_parameter_kpc = -210.0\n",
        &[
            "subhaloes.max_impact_parameter_kpc",
            "-210",
            "finite number > 0",
        ],
    );
    assert_names(
        "[bar]\nvertical_taper_kpc = 0.0\n",
        &["bar.vertical_taper_kpc", "0", "[1e-2, 1e2] kpc"],
    );
}

#[test]
fn negative_or_zero_speeds_are_refused() {
    assert_names(
        "[subhaloes]\nvelocity_dispersion_km_s = -200.0\n",
        &[
            "subhaloes.velocity_dispersion_km_s",
            "-200",
            "(0, 299792.458) km/s",
        ],
    );
    assert_names(
        "[subhaloes]\nstar_speed_km_s = 0.0\n",
        &["subhaloes.star_speed_km_s", "0", "(0, 299792.458) km/s"],
    );
    assert_names(
        "[galaxy]\ncircular_velocity_km_s = -230.0\n",
        &[
            "galaxy.circular_velocity_km_s",
            "-230",
            "(0, 299792.458) km/s",
        ],
    );
    assert_names(
        "[bar]\npattern_speed_km_s_kpc = 0.0\n",
        &["bar.pattern_speed_km_s_kpc", "0", "finite number > 0"],
    );
}

#[test]
fn mass_range_must_be_increasing() {
    assert_names(
        "[subhaloes]\nmass_min_msun = 1e10\nmass_max_msun = 1e9\n",
        &[
            "subhaloes.mass_min_msun",
            "10000000000",
            "below subhaloes.mass_max_msun = 1000000000",
        ],
    );
    // Equal ends are an empty range, refused too.
    assert_names(
        "[subhaloes]\nmass_min_msun = 1e8\nmass_max_msun = 1e8\n",
        &["subhaloes.mass_min_msun", "100000000", "below"],
    );
}

#[test]
fn zero_azimuthal_order_is_refused() {
    assert_names(
        "[resonance]\nn_phi = 0\n",
        &["resonance.n_phi", "= 0", "an integer in [1, 2147483647]"],
    );
}

#[test]
fn resonance_absent_for_the_pattern_speed_is_refused() {
    // n_r = -2, n_phi = 2: 2 Omega - 2 kappa < 0 < 2 Omega_p at every radius of the cored halo.
    assert_names(
        "[resonance]\nn_r = -2\n",
        &[
            "resonance.n_r",
            "= -2",
            "exists for bar.pattern_speed_km_s_kpc = 35",
        ],
    );
    // Co-rotation needs Omega_p below the central Omega = v0/r_core = 2300 km/s/kpc.
    assert_names(
        "[bar]\npattern_speed_km_s_kpc = 5000.0\n",
        &[
            "resonance.n_r",
            "= 0",
            "exists for bar.pattern_speed_km_s_kpc = 5000",
        ],
    );
}

#[test]
fn unknown_choices_are_refused_with_the_choices_allowed() {
    assert_names(
        "[bar]\nnormalisation = \"printed\"\n",
        &[
            "bar.normalisation",
            "\"printed\"",
            "\"corotation\" or \"as_printed\"",
        ],
    );
    assert_names(
        "[bar]\nmodel = \"dehnen\"\n",
        &["bar.model", "\"dehnen\"", "\"analytic\" or \"ferrers\""],
    );
    assert_names(
        "[subhaloes]\nprofile = \"nfw\"\n",
        &[
            "subhaloes.profile",
            "\"nfw\"",
            "\"plummer\" or \"hernquist\"",
        ],
    );
    assert_names(
        "[subhaloes]\nradial_normalisation = \"r200\"\n",
        &[
            "subhaloes.radial_normalisation",
            "\"r200\"",
            "\"within_r200\" or \"all_space\"",
        ],
    );
    assert_names(
        "[subhaloes]\nkick = \"galactic\"\n",
        &[
            "subhaloes.kick",
            "\"galactic\"",
            "\"fixed_centre\" or \"tidal\"",
        ],
    );
}

#[test]
fn out_of_range_dimensionless_values_are_refused() {
    assert_names(
        "[bar]\nstrength = 1.5\n",
        &["bar.strength", "1.5", "[1e-6, 1)"],
    );
    assert_names(
        "[bar]\nferrers_axis_ratio_z = 0.5\n",
        &[
            "bar.ferrers_axis_ratio_z",
            "0.5",
            "ferrers_axis_ratio_y = 0.4",
        ],
    );
    assert_names(
        "[subhaloes]\nwdm_mass_kev = 0.0\n",
        &["subhaloes.wdm_mass_kev", "0", "finite number > 0"],
    );
    assert_names(
        "[subhaloes]\ndensity_scale = -0.5\n",
        &["subhaloes.density_scale", "-0.5", "finite number > 0"],
    );
}

#[test]
fn errors_in_the_ensemble_and_flyby_sections_name_the_file_too() {
    // Those sections are validated by their owners' `resolve`; the loader adds the file name.
    assert_names("[ensemble]\nstars = 0\n", &["ensemble.stars", "0", ">= 1"]);
    assert_names(
        "[flyby]\nwhatever = 1\n",
        &["flyby.whatever", "1", "unknown field"],
    );
}

#[test]
fn toml_syntax_error_names_the_file_and_line() {
    let message = message("[galaxy]\ncircular_velocity_km_s = = 230\n");
    assert!(
        message.contains(FILE) && message.contains("line 2"),
        "{message}"
    );
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let path = std::path::Path::new("scenarios/does_not_exist.toml");
    match erasure::scenario::load(Some(path)) {
        Err(ScenarioError::Io { file, .. }) => assert_eq!(file, path.display().to_string()),
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

// ---- derived quantities, bounds and message details --------- ------------------------------

#[test]
fn keys_that_would_make_results_nan_or_infinite_are_refused_by_name() {
    // Each value passes its own key's check (finite, > 0) or once did, and gave NaN, infinity
    // or hours of quadrature together with the others.
    for (key, value, part) in [
        ("einasto_alpha", "0.01", "Gamma(3/alpha)"),
        ("host_r200_kpc", "1e-300", "[1e0, 1e4] kpc"),
        ("density_scale", "1e-320", "D_II"),
        ("mass_function_slope", "1e6", "N_loc(r_res)"),
        ("mass_max_msun", "1e300", "[1e-6, 1e13] M_sun"),
        ("mass_min_msun", "5e-324", "[1e-6, 1e13] M_sun"),
        ("scale_radius_factor", "1e-300", "r_s(M)"),
        ("velocity_dispersion_km_s", "1e-300", "panels"),
        ("velocity_dispersion_km_s", "1e300", "speed of light"),
    ] {
        assert_names(
            &format!("[subhaloes]\n{key} = {value}\n"),
            &[&format!("subhaloes.{key}"), value, part],
        );
    }
}

#[test]
fn a_derived_quantity_names_only_the_keys_that_were_changed() {
    // density_scale alone was set: the message names it and lists the others as defaults.
    let m = message("[subhaloes]\ndensity_scale = 1e-320\n");
    assert!(m.contains("key `subhaloes.density_scale` = 1e-320"), "{m}");
    assert!(m.contains("(at their defaults)"), "{m}");
}

#[test]
fn sizes_beyond_the_bounds_are_refused_with_the_figures() {
    assert_names(
        "[ensemble]\nstars = 1000000000000000\n",
        &["ensemble.stars", "1e13", "encounters", "per star per Myr"],
    );
    assert_names(
        "[ensemble]\nsteps_per_libration = 18446744073709551615\n",
        &["ensemble.steps_per_libration", "[8, 1048576]"],
    );
    // The interval follows the duration by default, so the duration is named.
    assert_names(
        "[ensemble]\nduration_gyr = 1e9\n",
        &["ensemble.duration_gyr", "1000000 output times"],
    );
    assert_names(
        "[ensemble]\noutput_interval_myr = 1e-9\n",
        &["ensemble.output_interval_myr", "1e-9", "output times"],
    );
    assert_names(
        "[flyby]\ngrid_masses = 100000\ngrid_impact_parameters = 100000\ngrid_speeds = 100000\n",
        &["flyby.grid_masses", "1e7 perturbed orbits", "4.000e15"],
    );
    assert_names(
        "[flyby]\nduration_gyr = 1e9\n",
        &["flyby.duration_gyr", "100] Gyr"],
    );
}

#[test]
fn the_hybrid_is_bounded_by_its_own_work_not_the_exact_process() {
    // 1e6 fiducial stars over 8 Gyr: 1.5e13 exact encounters (refused with the exact sampler),
    // but the hybrid draws ~500 strong encounters and ~14000 weak sums per star (allowed).
    assert!(parse("[ensemble]\nstars = 1000000\n", FILE).is_ok());
    assert_names(
        "[ensemble]\nstars = 1000000\nsampler = \"exact\"\n",
        &["ensemble.stars", "1e13", "encounters"],
    );
    // and the hybrid's own count still bounds it
    assert_names(
        "[ensemble]\nstars = 10000000000\n",
        &["ensemble.stars", "1e13", "strong encounters"],
    );
}

#[test]
fn the_hybrid_takes_the_calibrated_response_with_fixed_centre_kicks_only() {
    use erasure::montecarlo::hybrid::SamplerChoice;
    use erasure::scenario::ResponseModel;
    let calibrated = "[subhaloes]\nresponse = \"calibrated\"\n";
    // accepted: the default hybrid with fixed-centre kicks (`montecarlo::hybrid`, "Calibrated
    // response"), also at 1e6 stars, which the size check counts with the calibrated split
    let s = parse(calibrated, FILE).expect("calibrated fixed-centre hybrid");
    assert_eq!(s.subhaloes.response, ResponseModel::Calibrated);
    assert!(matches!(s.ensemble.sampler, SamplerChoice::Hybrid { .. }));
    assert!(parse(&format!("{calibrated}[ensemble]\nstars = 1000000\n"), FILE).is_ok());
    // refused: tidal kicks (the hybrid's calibrated weak sums are fixed-centre ones) ...
    let tidal = "[subhaloes]\nresponse = \"calibrated\"\nkick = \"tidal\"\n";
    assert_names(
        tidal,
        &[
            "ensemble.sampler",
            "\"hybrid\"",
            "\"exact\"",
            "subhaloes.kick = \"tidal\"",
        ],
    );
    // ... and [rare_events] (its strong-set check knows only the impulse's split; the limit and
    // the class are ones the impulse's hybrid holds)
    let rare = format!(
        "{calibrated}[ensemble]\nweak_kick_limit = 0.01\n[rare_events]\nmass_min_msun = 3e9\n\
         impact_parameter_max_kpc = 5.0\n"
    );
    assert_names(
        &rare,
        &[
            "ensemble.sampler",
            "\"hybrid\"",
            "\"exact\"",
            "[rare_events]",
        ],
    );
    // both load with the exact sampler, and without the calibrated response
    let impulse = |text: &str| text.replace("response = \"calibrated\"", "response = \"impulse\"");
    for text in [
        format!("{tidal}[ensemble]\nsampler = \"exact\"\n"),
        impulse(tidal),
        rare.replace("weak_kick_limit = 0.01", "sampler = \"exact\""),
        impulse(&rare),
    ] {
        assert!(parse(&text, FILE).is_ok(), "{text}");
    }
}

#[test]
fn a_short_run_needs_no_output_interval() {
    // The default interval follows the duration (min(250 Myr, duration)); the resolved
    // scenario records the value used.
    let s = parse("[ensemble]\nduration_gyr = 0.2\n", FILE).unwrap();
    let e = s.resolved.ensemble.unwrap();
    assert_eq!(e.output_interval_myr, Some(200.0));
    let s = parse("[ensemble]\nduration_gyr = 3\n", FILE).unwrap();
    assert_eq!(
        s.resolved.ensemble.unwrap().output_interval_myr,
        Some(250.0)
    );
    // An interval given is kept, and checked against the duration.
    assert_names(
        "[ensemble]\nduration_gyr = 0.2\noutput_interval_myr = 250\n",
        &["ensemble.output_interval_myr", "250", "at most"],
    );
}

#[test]
fn long_values_are_echoed_cut_to_80_characters() {
    let long = "x".repeat(100_000);
    let m = message(&format!("[bar]\nmodel = \"{long}\"\n"));
    assert!(m.contains("…(100002 bytes)"), "{}", &m[..m.len().min(400)]);
    assert!(m.len() < 400, "{} bytes", m.len());
    let m = message(&format!("[bar]\nstrength = \"{long}\"\n"));
    assert!(m.len() < 600, "{} bytes", m.len());
    // A long number is shown in exponent form.
    assert_names("[subhaloes]\nmass_max_msun = 1e300\n", &["= 1e300:"]);
}

#[test]
fn integer_keys_state_their_real_minimum_and_maximum() {
    assert_names(
        "[ensemble]\nstars = 2.5\n",
        &["ensemble.stars", "2.5", "an integer >= 1"],
    );
    assert_names(
        "[flyby]\nslow_angles = -3\n",
        &["flyby.slow_angles", "-3", "an integer >= 1"],
    );
    assert_names(
        "[ensemble]\nsteps_per_libration = -1\n",
        &["ensemble.steps_per_libration", "an integer >= 8"],
    );
    assert_names(
        "[resonance]\nn_phi = 9223372036854775807\n",
        &["resonance.n_phi", "an integer in [1, 2147483647]"],
    );
}

#[test]
fn an_array_of_tables_is_explained() {
    assert_names(
        "[[galaxy]]\ncircular_velocity_km_s = 200\n",
        &["[[galaxy]]", "must be a table", "write `[galaxy]`"],
    );
}

#[test]
fn a_scenario_file_is_read_up_to_4_mib() {
    match erasure::scenario::load(Some(std::path::Path::new("/dev/zero"))) {
        Err(e @ ScenarioError::Io { .. }) => assert!(e.to_string().contains("4 MiB"), "{e}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

#[test]
fn a_date_or_time_is_reported_as_what_it_is() {
    assert_names(
        "[bar]\nstrength = 1979-05-27T07:32:00Z\n",
        &[
            "bar.strength",
            "found a date-time `1979-05-27T07:32:00Z`; expected a number",
        ],
    );
    assert_names(
        "[flyby]\ndelays_gyr = [0.0, 07:32:00]\n",
        &["flyby.delays_gyr", "found a time `07:32:00`"],
    );
    assert!(!message("[bar]\nstrength = 1979-05-27\n").contains("map"));
}

#[test]
fn hidden_characters_of_a_file_are_escaped_in_the_message() {
    let m = message("[bar]\nstrength = \"x\u{202e}y\"\n");
    assert!(m.contains("\\u{202e}") && !m.contains('\u{202e}'), "{m}");
    // A raw NUL is a TOML syntax error, whose message quotes the line.
    let m = message("[bar]\nmodel = \"a\0b\"\n");
    assert!(m.contains("\\0") && !m.contains('\0'), "{m}");
}

#[test]
fn a_reference_delay_outside_the_delays_is_refused() {
    assert_names(
        "[flyby]\ndelays_gyr = [0.0, 0.1]\n",
        &[
            "flyby.reference_delay_gyr",
            "0.025",
            "one of flyby.delays_gyr = [0.0, 0.1] Gyr",
        ],
    );
    assert!(
        parse(
            "[flyby]\ndelays_gyr = [0.0, 0.1]\nreference_delay_gyr = 0.1\n",
            FILE
        )
        .is_ok()
    );
}
