//! Scenario files: defaults, the shipped scenarios, the resolved record, and
//! the resonance of a Ferrers-barred scenario (docs/design.md 2.6).

use erasure::galaxy::BarNormalisation;
use erasure::orbit::bar_fourier::{circular_velocity, m2_amplitude};
use erasure::resonance::flat_curve_radius;
use erasure::scenario::{
    BarModel, DEFAULT_SEED, FIDUCIAL_SOURCE, FIDUCIAL_TOML, Scenario, load, parse,
};
use erasure::subhalo::KickFrame;
use erasure::subhalo::{ProfileKind, RadialNormalisation};
use std::path::{Path, PathBuf};

fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn shipped() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(scenario_dir())
        .expect("scenarios/ exists")
        .map(|entry| entry.expect("readable entry").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "toml"))
        .collect();
    paths.sort();
    paths
}

/// The scenario with its `source` blanked, to compare what two texts mean.
fn meaning(mut scenario: Scenario) -> Scenario {
    scenario.source.clear();
    scenario
}

#[test]
fn empty_file_equals_the_embedded_fiducial_scenario() {
    let empty = parse("", "empty.toml").expect("an empty file is valid");
    let fiducial = load(None).expect("the embedded fiducial scenario is valid");
    assert_eq!(fiducial.source, FIDUCIAL_SOURCE);
    // The embedded text is the shipped file, byte for byte.
    let shipped = std::fs::read_to_string(scenario_dir().join("fiducial.toml")).unwrap();
    assert_eq!(FIDUCIAL_TOML, shipped);
    assert_eq!(meaning(empty), meaning(fiducial));
}

#[test]
fn defaults_are_the_papers_fiducial_model() {
    // The paper's fiducial values (the paper's sec:discussion, eq. scale_radius, eq. shmf with
    // the Aquarius m0, and the Einasto fit of Springel et al. 2008).
    let s = parse("", "empty.toml").unwrap();
    assert_eq!(s.seed, DEFAULT_SEED);
    assert_eq!(
        (s.galaxy.circular_velocity, s.galaxy.core_radius),
        (230.0, 0.1)
    );
    assert_eq!(
        (s.bar.pattern_speed, s.bar.strength, s.bar.scale_length),
        (35.0, 0.02, 1.6)
    );
    assert_eq!((s.resonance.n_r, s.resonance.n_phi), (0, 2));
    let h = &s.subhaloes;
    assert_eq!(h.profile, ProfileKind::Plummer);
    assert_eq!((h.scale_radius_at_1e8, h.scale_radius_factor), (1.62, 1.0));
    assert_eq!((h.mass_min, h.mass_max), (1e5, 1e10));
    assert_eq!(
        (
            h.mass_function_amplitude,
            h.mass_function_pivot,
            h.mass_function_slope
        ),
        (3.26e-5, 2.52e7, 1.9)
    );
    assert_eq!((h.wdm_mass_kev, h.wdm_suppression_exponent), (None, 1.3));
    assert_eq!((h.density_scale, h.velocity_dispersion), (1.0, 200.0));
    assert_eq!((h.max_impact_parameter, h.host_r200), (210.0, 210.0));
    assert_eq!(
        (h.einasto_alpha, h.einasto_r_minus2_over_r200),
        (0.678, 0.81)
    );
    assert_eq!(h.radial_normalisation, RadialNormalisation::WithinR200);
    assert_eq!(h.kick, KickFrame::FixedCentre);
    assert_eq!(s.bar.vertical_taper, None);
    assert!((s.bar.ferrers_mass.log10() - 9.15).abs() < 1e-12);
}

#[test]
fn star_speed_defaults_to_the_circular_speed_at_the_resonance() {
    for text in [
        "",
        "[resonance]\nn_r = 1\n",
        "[galaxy]\ncore_radius_kpc = 3.0\n",
    ] {
        let s = parse(text, "t.toml").unwrap();
        let r = flat_curve_radius(s.order(), s.galaxy.circular_velocity, s.bar.pattern_speed);
        let v_c = s.halo().circular_velocity(r);
        assert_eq!(s.subhaloes.star_speed, v_c, "{text}");
        assert_eq!(s.resolved_json()["subhaloes"]["star_speed_km_s"], v_c);
    }
    // Below v0 by the core: v_c(6.571 kpc) = 230 / sqrt(1 + (0.1/6.571)^2) = 229.97 km/s.
    let s = parse("", "t.toml").unwrap();
    assert!((s.subhaloes.star_speed - 229.97).abs() < 0.005);
    let given = parse("[subhaloes]\nstar_speed_km_s = 230.0\n", "t.toml").unwrap();
    assert_eq!(given.subhaloes.star_speed, 230.0);
}

#[test]
fn hernquist_profile_takes_the_hernquist_scale_radius_unless_given() {
    let s = parse("[subhaloes]\nprofile = \"hernquist\"\n", "t.toml").unwrap();
    assert_eq!(s.subhaloes.profile, ProfileKind::Hernquist);
    assert_eq!(s.subhaloes.scale_radius_at_1e8, 1.05);
    let s = parse(
        "[subhaloes]\nprofile = \"hernquist\"\nscale_radius_at_1e8_kpc = 2.0\n",
        "t.toml",
    )
    .unwrap();
    assert_eq!(s.subhaloes.scale_radius_at_1e8, 2.0);
}

#[test]
fn every_shipped_scenario_loads_and_says_what_it_reproduces() {
    let paths = shipped();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "fiducial",
        "wdm_3kev",
        "wdm_5kev",
        "concentrated_fs0.3",
        "hernquist",
        "as_printed_bar",
        "ferrers_bar",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "scenarios/{expected}.toml missing"
        );
    }
    for path in &paths {
        let scenario = load(Some(path)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scenario.source, path.display().to_string());
        let text = std::fs::read_to_string(path).unwrap();
        let header = text.lines().take_while(|l| l.starts_with('#')).count();
        assert!(header >= 3, "{}: needs a header comment", path.display());
        assert!(
            text.contains("takes"),
            "{}: header must say how long it takes",
            path.display()
        );
    }
}

#[test]
fn shipped_variants_change_only_what_their_names_say() {
    let fiducial = load(None).unwrap();
    let file = |name: &str| load(Some(&scenario_dir().join(name))).unwrap();
    assert_eq!(
        meaning(file("fiducial.toml")),
        meaning(fiducial.clone()),
        "scenarios/fiducial.toml must equal the defaults"
    );
    let mut expected = fiducial.subhaloes;
    expected.wdm_mass_kev = Some(3.0);
    assert_eq!(file("wdm_3kev.toml").subhaloes, expected);
    expected.wdm_mass_kev = Some(5.0);
    assert_eq!(file("wdm_5kev.toml").subhaloes, expected);
    let mut expected = fiducial.subhaloes;
    expected.scale_radius_factor = 0.3;
    assert_eq!(file("concentrated_fs0.3.toml").subhaloes, expected);
    let mut expected = fiducial.subhaloes;
    expected.profile = ProfileKind::Hernquist;
    expected.scale_radius_at_1e8 = 1.05;
    assert_eq!(file("hernquist.toml").subhaloes, expected);
    let printed = file("as_printed_bar.toml");
    assert_eq!(
        printed.bar.normalisation,
        erasure::galaxy::BarNormalisation::AsPrinted
    );
    assert_eq!(printed.subhaloes, fiducial.subhaloes);
    // The Ferrers scenario writes its bar's keys out, but they are the defaults: only the model
    // changes.
    let ferrers = file("ferrers_bar.toml");
    assert_eq!(ferrers.bar.model, BarModel::Ferrers);
    assert_eq!(
        meaning(ferrers.with_bar(BarModel::Analytic, BarNormalisation::Corotation)),
        meaning(fiducial)
    );
}

#[test]
fn resolved_toml_parses_back_to_the_same_scenario() {
    for path in shipped() {
        let scenario = load(Some(&path)).unwrap();
        let again = parse(&scenario.resolved_toml(), "resolved.toml")
            .unwrap_or_else(|e| panic!("{}: {e}\n{}", path.display(), scenario.resolved_toml()));
        assert_eq!(meaning(again), meaning(scenario), "{}", path.display());
    }
}

#[test]
fn resolved_json_records_every_key_of_every_section() {
    let json = load(None).unwrap().resolved_json();
    let keys = |section: &str| -> Vec<String> {
        json[section]
            .as_object()
            .unwrap_or_else(|| panic!("no section {section}"))
            .keys()
            .cloned()
            .collect()
    };
    assert_eq!(json["seed"], DEFAULT_SEED);
    assert_eq!(
        keys("galaxy"),
        ["circular_velocity_km_s", "core_radius_kpc"]
    );
    assert_eq!(
        keys("bar"),
        [
            "pattern_speed_km_s_kpc",
            "strength",
            "scale_length_kpc",
            "normalisation",
            "model",
            "ferrers_mass_msun",
            "ferrers_semi_major_axis_kpc",
            "ferrers_axis_ratio_y",
            "ferrers_axis_ratio_z",
            "vertical_taper_kpc",
        ]
    );
    assert_eq!(keys("resonance"), ["n_r", "n_phi"]);
    assert_eq!(keys("subhaloes").len(), 21);
    // Absent-by-default keys are recorded as null, not dropped.
    assert!(json["subhaloes"]["wdm_mass_kev"].is_null());
    assert!(json["subhaloes"]["response_table"].is_null());
    assert!(json["bar"]["vertical_taper_kpc"].is_null());
    assert!(json["ensemble"].is_object() && json["flyby"].is_object());
}

#[test]
fn with_seed_replaces_the_seed_in_the_scenario_and_its_record() {
    let s = load(None).unwrap().with_seed(7);
    assert_eq!(s.seed, 7);
    assert_eq!(s.resolved_json()["seed"], 7);
    assert_eq!(parse(&s.resolved_toml(), "r.toml").unwrap().seed, 7);
}

#[test]
fn resonance_after_load_is_the_one_the_file_asks_for() {
    let s = parse("[resonance]\nn_r = 1\n", "olr.toml").unwrap();
    let res = s.resonance().expect("validated at load");
    assert_eq!((res.order.n_r, res.order.n_phi), (1, 2));
    assert!((res.radius - 230.0 / 35.0 * (1.0 + 0.5 * 2f64.sqrt())).abs() < 1e-12);
}

fn ferrers() -> Scenario {
    parse("[bar]\nmodel = \"ferrers\"\n", "ferrers.toml").unwrap()
}

#[test]
fn ferrers_resonance_has_the_numbers_design_states_for_the_authors_bar() {
    // docs/design.md 2.6 states these to the digits checked here: the authors' Ferrers bar has an
    // m = 2 amplitude "of only about 20 (km/s)^2" at co-rotation (one digit: 15..25), its
    // monopole raises v_c at r_res "by about 2 km/s" (1.5..2.5) and moves co-rotation "to about
    // 6.63 kpc" (three digits), and tau_lib is "about 5 Gyr" (4.5..5.5).
    let s = ferrers();
    let res = s.resonance().expect("validated at load");
    assert!(
        (res.radius - 6.63).abs() < 0.005,
        "r_res = {} kpc",
        res.radius
    );
    assert!(
        (15.0..25.0).contains(&res.epsilon),
        "epsilon = {}",
        res.epsilon
    );
    let tau = erasure::units::to_gyr(res.libration_period());
    assert!((4.5..5.5).contains(&tau), "tau_lib = {tau} Gyr");
    let host = s.host_galaxy().unwrap();
    let raised = circular_velocity(&host, res.radius) - s.halo().circular_velocity(res.radius);
    assert!((1.5..2.5).contains(&raised), "v_c raised by {raised} km/s");
    // The analytic bar of the same scenario is the one docs/design.md compares with (epsilon = 529).
    let analytic = s
        .with_bar(BarModel::Analytic, BarNormalisation::Corotation)
        .resonance()
        .unwrap();
    assert!((analytic.epsilon - 529.0).abs() < 0.5);
}

#[test]
fn ferrers_resonance_is_corotation_of_the_full_potential_with_its_m2_amplitude() {
    let s = ferrers();
    let res = s.resonance().unwrap();
    let host = s.host_galaxy().unwrap();
    // Co-rotation: Omega = v_c/R of the azimuthally averaged halo + bar equals Omega_p, to the
    // bisection's resolution (the residual of v_c/R is ~1e-16 relative; 1e-10 allows for the
    // 128-point azimuthal average's rounding).
    let omega = circular_velocity(&host, res.radius) / res.radius;
    assert!((omega / s.bar.pattern_speed - 1.0).abs() < 1e-10, "{omega}");
    assert_eq!(res.radius_exact, res.radius);
    let phi2 = m2_amplitude(&s.ferrers_bar().unwrap(), res.radius);
    assert!(
        phi2 < 0.0,
        "the bar's quadrupole is a trough along its major axis"
    );
    assert!((res.epsilon - phi2.abs()).abs() <= 1e-12 * res.epsilon);
    // alpha is the paper's flat-curve form at that radius with the halo's v_c.
    let lz = res.radius * s.halo().circular_velocity(res.radius);
    assert!((res.alpha + 4.0 * 230.0f64.powi(2) / (lz * lz)).abs() < 1e-12 * res.alpha.abs());
}

#[test]
fn ferrers_resonance_tends_to_the_halo_corotation_as_the_bar_mass_vanishes() {
    // A light bar's monopole shifts r_res by ~ G M / v0^2 ~ 1e-8 kpc for M = 1e3 M_sun, so r_res
    // is the halo's exact co-rotation radius sqrt((v0/Omega_p)^2 - r_core^2) to 1e-6 kpc; the
    // potential is linear in M, so epsilon/M does not depend on M (to the same ~1e-8).
    let light = |m: f64| {
        parse(
            &format!("[bar]\nmodel = \"ferrers\"\nferrers_mass_msun = {m}\n"),
            "light.toml",
        )
        .unwrap()
        .resonance()
        .unwrap()
    };
    let (a, b) = (light(1e3), light(2e3));
    let halo_root = ((230.0f64 / 35.0).powi(2) - 0.1f64.powi(2)).sqrt();
    assert!(
        (a.radius - halo_root).abs() < 1e-6,
        "{} vs {halo_root}",
        a.radius
    );
    assert!(
        (b.epsilon / a.epsilon - 2.0).abs() < 1e-6,
        "{} {}",
        a.epsilon,
        b.epsilon
    );
}

#[test]
fn ferrers_bar_that_places_no_resonance_is_rejected_at_load_naming_the_key() {
    // 1e13 M_sun inside 3.5 kpc: Omega exceeds Omega_p everywhere between 0.2 and 5 r_CR.
    let err = parse(
        "[bar]\nmodel = \"ferrers\"\nferrers_mass_msun = 1e13\n",
        "heavy.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("heavy.toml") && err.contains("bar.model") && err.contains("ferrers_*"),
        "{err}"
    );
    // The same keys with the analytic model load: the check is the Ferrers model's.
    assert!(parse("[bar]\nferrers_mass_msun = 1e13\n", "heavy.toml").is_ok());
}

#[test]
fn resonance_provenance_says_which_bar_gave_epsilon_and_r_res() {
    let analytic = load(None).unwrap().resonance_provenance();
    assert!(analytic.contains("\"analytic\"") && analytic.contains("corotation"));
    assert!(analytic.contains("flat-curve") && analytic.contains("|Phi_b(r_res)|"));
    let ferrers = ferrers().resonance_provenance();
    assert!(ferrers.contains("\"ferrers\"") && ferrers.contains("full potential"));
    assert!(ferrers.contains("m = 2"));
}

#[test]
fn bar_replacements_are_recorded_so_the_record_parses_back_to_them() {
    let s = load(None)
        .unwrap()
        .with_bar(BarModel::Ferrers, BarNormalisation::AsPrinted)
        .with_ferrers(1e9, 4.0, 0.5, 0.25);
    let again = parse(&s.resolved_toml(), "resolved.toml").unwrap();
    assert_eq!(meaning(again), meaning(s));
}
