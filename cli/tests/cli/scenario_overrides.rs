//! Scenario overrides: `--set KEY=VALUE` is editing the file. The JSON of a
//! command with `--set` equals, to the bit, the JSON of the same command on the edited file
//! (the provenance's command line aside), for keys of different sections and commands; a bad
//! key or value through `--set` gives the file's error naming the key; derived defaults follow
//! the overridden keys; `Scenario::with_override` is the same in the library.

use erasure::scenario::{Scenario, ScenarioError, load, parse};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Small enough for a fraction of a second per command (the Monte Carlo counts M > 1e8 only).
const BASE: &str = r#"
seed = 111
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 3
duration_gyr = 0.5
output_interval_myr = 250
"#;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("erasure-h4-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn erasure(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_erasure"))
        .args(args)
        .output()
        .expect("the erasure binary runs")
}

fn json(args: &[&str]) -> Value {
    let out = erasure(args);
    assert!(
        out.status.success(),
        "erasure {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // What may differ: the command line, where the scenario came from, wall-clock timings.
    v["provenance"]
        .as_object_mut()
        .expect("a provenance object")
        .remove("command");
    for key in [
        "scenario_source",
        "seconds_per_perturbed_orbit",
        "wall_seconds",
    ] {
        v.as_object_mut().unwrap().remove(key);
    }
    v
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn set_equals_editing_the_file_bit_for_bit() {
    let dir = tmpdir("set");
    let base = dir.join("base.toml");
    std::fs::write(&base, BASE).unwrap();
    // (command, --set arguments), keys of every section.
    let cases: [(&str, &[&str]); 4] = [
        (
            "analytic",
            &["subhaloes.wdm_mass_kev=3", "bar.normalisation=as_printed"],
        ),
        (
            "analytic",
            &["galaxy.circular_velocity_km_s=220", "resonance.n_r=1"],
        ),
        (
            "run",
            &["ensemble.stars=2", "seed=7", "subhaloes.kick=\"tidal\""],
        ),
        ("flyby", &["flyby.slow_angles=1", "flyby.duration_gyr=3.0"]),
    ];
    for (command, sets) in cases {
        // The edited file: the base with the overridden keys written into their sections.
        let mut edited: toml::Table = BASE.parse().unwrap();
        for set in sets {
            let (key, value) = erasure::scenario::parse_assignment(set).unwrap();
            match key.split_once('.') {
                None => edited.insert(key, value),
                Some((section, name)) => edited
                    .entry(section)
                    .or_insert_with(|| toml::Value::Table(Default::default()))
                    .as_table_mut()
                    .unwrap()
                    .insert(name.to_string(), value),
            };
        }
        let file = dir.join(format!("{command}-edited.toml"));
        std::fs::write(&file, toml::to_string(&edited).unwrap()).unwrap();

        let mut args = vec![command, path_str(&base), "--json"];
        for set in sets {
            args.extend(["--set", set]);
        }
        let with_set = json(&args);
        let with_file = json(&[command, path_str(&file), "--json"]);
        assert_eq!(with_set, with_file, "{command} {sets:?}");
        // Control: the override did something (the comparison can fail).
        let plain = json(&[command, path_str(&base), "--json"]);
        assert_ne!(with_set, plain, "{command} {sets:?} changed nothing");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn seed_and_stars_flags_are_shorthands_for_set() {
    let dir = tmpdir("shorthand");
    let base = dir.join("base.toml");
    std::fs::write(&base, BASE).unwrap();
    let flags = json(&[
        "run",
        path_str(&base),
        "--json",
        "--seed",
        "5",
        "--stars",
        "2",
    ]);
    let set = json(&[
        "run",
        path_str(&base),
        "--json",
        "--set",
        "seed=5",
        "--set",
        "ensemble.stars=2",
    ]);
    assert_eq!(flags, set);
    assert_eq!(flags["stars"], 2);
    assert!(
        flags["provenance"]["scenario_toml"]
            .as_str()
            .unwrap()
            .contains("stars = 2")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The error text after the `file:` label (the label names the file, and for `--set` the
/// overrides).
fn after_label(error: &ScenarioError) -> String {
    match error {
        ScenarioError::Invalid { error, .. } => {
            format!(
                "key `{}` = {}: allowed: {}",
                error.key, error.value, error.allowed
            )
        }
        ScenarioError::Parse { message, .. } => message.clone(),
        ScenarioError::Io { .. } => panic!("unexpected I/O error"),
    }
}

#[test]
fn a_bad_value_or_key_through_set_gives_the_files_error_naming_the_key() {
    let fiducial = load(None).unwrap();
    // A bad value: exactly the file's message after the label.
    let by_file = parse("[subhaloes]\nmass_min_msun = -1.0\n", "bad.toml").unwrap_err();
    let by_set = fiducial
        .with_override("subhaloes.mass_min_msun", toml::Value::Float(-1.0))
        .unwrap_err();
    assert_eq!(after_label(&by_set), after_label(&by_file));
    assert!(
        by_set.to_string().contains("subhaloes.mass_min_msun"),
        "{by_set}"
    );
    // A wrong type and an unknown key: toml's message, naming the dotted key.
    for (key, value, file) in [
        (
            "ensemble.stars",
            toml::Value::String("many".into()),
            "[ensemble]\nstars = \"many\"\n",
        ),
        (
            "subhaloes.nonsense",
            toml::Value::Integer(3),
            "[subhaloes]\nnonsense = 3\n",
        ),
    ] {
        let by_set = fiducial.with_override(key, value).unwrap_err();
        let by_file = parse(file, "bad.toml").unwrap_err();
        let (set_text, file_text) = (after_label(&by_set), after_label(&by_file));
        assert!(set_text.contains(&format!("key `{key}`")), "{set_text}");
        // The same toml message after the quoted line (the file's also gives its line number).
        let tail = |t: &str| t.split_once("): ").map(|(_, m)| m.to_string()).unwrap();
        assert_eq!(
            tail(&set_text),
            tail(&file_text),
            "{set_text} / {file_text}"
        );
    }
    // Through the binary: non-zero, nothing on stdout, the key named on stderr.
    let out = erasure(&["analytic", "--json", "--set", "subhaloes.nonsense=3"]);
    assert!(!out.status.success() && out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("subhaloes.nonsense") && err.contains("unknown field"),
        "{err}"
    );
    let out = erasure(&["analytic", "--set", "no_equals_sign"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("KEY=VALUE"));
}

#[test]
fn overrides_re_derive_the_defaults_that_follow_them() {
    // v_* defaults to v_c(r_res): overriding v0 moves it, as writing v0 into the file does;
    // a given v_* stays.
    let fiducial = load(None).unwrap();
    let slower = fiducial
        .with_override("galaxy.circular_velocity_km_s", toml::Value::Float(200.0))
        .unwrap();
    let by_file: Scenario = parse("[galaxy]\ncircular_velocity_km_s = 200.0\n", "f.toml").unwrap();
    assert_eq!(slower.subhaloes.star_speed, by_file.subhaloes.star_speed);
    assert!(slower.subhaloes.star_speed < fiducial.subhaloes.star_speed - 20.0);
    assert_eq!(slower.resolved, by_file.resolved);
    let pinned = fiducial
        .with_override("subhaloes.star_speed_km_s", toml::Value::Float(230.0))
        .unwrap()
        .with_override("galaxy.circular_velocity_km_s", toml::Value::Float(200.0))
        .unwrap();
    assert_eq!(pinned.subhaloes.star_speed, 230.0);
    // The source and the seed survive; overrides stack.
    let seeded = fiducial
        .with_seed(9)
        .with_override("ensemble.stars", toml::Value::Integer(5));
    let seeded = seeded.unwrap();
    assert_eq!((seeded.seed, seeded.ensemble.stars), (9, 5));
    assert_eq!(seeded.source, fiducial.source);
}

/// The message of a `--set` that must be refused.
fn refused(base: &Scenario, key: &str, value: toml::Value) -> String {
    match base.with_override(key, value) {
        Ok(_) => panic!("--set {key}=... was accepted"),
        Err(e) => e.to_string(),
    }
}

/// stderr of an `erasure` command that must fail, after checking that it failed with nothing
/// on stdout.
fn failure(args: &[&str]) -> String {
    let out = erasure(args);
    assert!(!out.status.success(), "erasure {args:?} succeeded");
    assert!(out.stdout.is_empty(), "erasure {args:?} printed results");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_whole_section_cannot_be_set_so_the_files_other_keys_stay() {
    let dir = tmpdir("section");
    let file = dir.join("bar.toml");
    std::fs::write(&file, "[bar]\nscale_length_kpc = 2.0\n").unwrap();
    let base = load(Some(&file)).unwrap();
    let table: toml::Value = "strength = 0.03".parse::<toml::Table>().unwrap().into();
    let m = refused(&base, "bar", table);
    for part in [
        "key `bar`",
        "strength = 0.03",
        "section",
        "`bar.KEY=VALUE`",
        "`seed`",
    ] {
        assert!(m.contains(part), "`{part}` missing from: {m}");
    }
    // Any value, not only a table: a section is not a key.
    refused(&base, "bar", toml::Value::Float(0.03));
    // Control: the key itself keeps the file's other keys.
    let set = base
        .with_override("bar.strength", toml::Value::Float(0.03))
        .unwrap();
    assert_eq!((set.bar.strength, set.bar.scale_length), (0.03, 2.0));
    // Through the command line.
    let err = failure(&["analytic", path_str(&file), "--set", "bar={strength=0.03}"]);
    assert!(err.contains("bar.KEY=VALUE"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_newline_or_control_character_in_set_is_refused() {
    let parse = erasure::scenario::parse_assignment;
    let m = parse("bar.strength=0.03\n[galaxy]\ncircular_velocity_km_s=1").unwrap_err();
    for part in ["VALUE", "`\\n`", "one TOML value on one line"] {
        assert!(m.contains(part), "`{part}` missing from: {m}");
    }
    assert!(!m.contains('\n'), "{m}");
    let m = parse("bar.str\0ength=0.03").unwrap_err();
    assert!(m.contains("KEY") && m.contains("`\\0`"), "{m}");
    assert!(!m.contains('\0'), "{m}");
    assert!(parse("bar.model=fer\u{202e}rers").is_err());
    assert!(parse("bar.strength=\t0.03").is_err());
    // Control: spaces around either side are fine.
    assert_eq!(
        parse(" bar.strength = 0.03 ").unwrap(),
        ("bar.strength".to_string(), toml::Value::Float(0.03))
    );
    // The command line neither runs nor echoes the text after the newline raw.
    let err = failure(&[
        "analytic",
        "--set",
        "bar.strength=0.03\n[galaxy]\ncircular_velocity_km_s=1",
    ]);
    assert!(
        err.contains("control or invisible character") && !err.contains("\n[galaxy]"),
        "{err}"
    );
}

#[test]
fn a_refused_value_is_named_first_and_a_shorthand_only_when_it_is_its_own() {
    let err = failure(&["run", "--seed", "5", "--set", "subhaloes.density_scale=-1"]);
    let first = err.lines().next().unwrap();
    assert!(first.contains("subhaloes.density_scale"), "{err}");
    assert!(!err.contains("shorthand"), "{err}");
    // The shorthand's own value refused: then the flag is named.
    let err = failure(&["run", "--stars", "1000000000000000000"]);
    let first = err.lines().next().unwrap();
    assert!(
        first.contains("--stars 1000000000000000000 (shorthand for --set ensemble.stars="),
        "{err}"
    );
    assert!(err.contains("ensemble.stars"), "{err}");
    let err = failure(&["flyby-grid", "--geometry", "diagonal"]);
    assert!(
        err.lines().next().unwrap().contains("--geometry diagonal"),
        "{err}"
    );
    let err = failure(&[
        "flyby-grid",
        "--geometry",
        "vertical",
        "--set",
        "flyby.grid_masses=0",
    ]);
    assert!(!err.contains("--geometry"), "{err}");
}

#[test]
fn an_unknown_section_or_key_through_set_is_named_with_those_allowed() {
    let fiducial = load(None).unwrap();
    let m = refused(&fiducial, "nosuch.key", toml::Value::Integer(1));
    for part in [
        "nosuch.key",
        "no section `nosuch`",
        "`galaxy`",
        "`kick_response`",
    ] {
        assert!(m.contains(part), "`{part}` missing from: {m}");
    }
    // No line of a merged text the user never wrote.
    assert!(!m.contains("line ") && !m.contains("[nosuch]"), "{m}");
    let m = refused(&fiducial, "colour", toml::Value::Integer(1));
    assert!(m.contains("`colour`") && m.contains("`subhaloes`"), "{m}");
    let m = refused(&fiducial, "seed.x", toml::Value::Integer(1));
    assert!(m.contains("`seed` is a key, not a section"), "{m}");
    // An unknown key of a known section lists that section's keys.
    let m = refused(&fiducial, "bar.strenght", toml::Value::Float(0.1));
    assert!(
        m.contains("bar.strenght") && m.contains("`strength`"),
        "{m}"
    );
    assert!(!m.contains("line "), "{m}");
}

#[test]
fn every_echo_of_set_input_is_short() {
    let fiducial = load(None).unwrap();
    let long = "k".repeat(100_000);
    let m = refused(
        &fiducial,
        &format!("subhaloes.{long}"),
        toml::Value::Integer(1),
    );
    assert!(m.len() < 2_000, "{} bytes", m.len());
    assert!(m.contains("(100010 bytes)"), "{}", &m[..400]);
    // 1e300 written out in full is echoed in its shortest form.
    let digits = format!("1{}", "0".repeat(300));
    let (key, value) =
        erasure::scenario::parse_assignment(&format!("subhaloes.mass_max_msun={digits}.0"))
            .unwrap();
    let m = refused(&fiducial, &key, value);
    assert!(m.contains("subhaloes.mass_max_msun = 1e300"), "{m}");
    assert!(!m.contains("0000000000"), "{m}");
    // A `--set` the command line refuses is not echoed whole by clap either.
    let err = failure(&["analytic", "--set", &long]);
    assert!(
        err.len() < 2_000 && err.contains("KEY=VALUE"),
        "{}",
        err.len()
    );
    let err = failure(&["scan", "--vary", &long, "--out", "x.h5"]);
    assert!(err.len() < 2_000, "{}", err.len());
}

#[test]
fn a_date_is_reported_as_a_date() {
    let fiducial = load(None).unwrap();
    let (key, value) = erasure::scenario::parse_assignment("bar.strength=1979-05-27").unwrap();
    let m = refused(&fiducial, &key, value);
    assert!(
        m.contains("found a date `1979-05-27`; expected a number"),
        "{m}"
    );
    assert!(!m.contains("map"), "{m}");
}

#[test]
fn hidden_characters_are_escaped_in_every_echo() {
    let fiducial = load(None).unwrap();
    let m = refused(
        &fiducial,
        "bar.model",
        toml::Value::String("fer\u{202e}rers\u{0}".into()),
    );
    assert!(m.contains("\\u{202e}") && m.contains("\\0"), "{m}");
    assert!(!m.contains('\u{202e}') && !m.contains('\0'), "{m}");
}

#[test]
fn a_reference_delay_must_be_one_of_the_delays() {
    let fiducial = load(None).unwrap();
    for value in [1e300, 0.03] {
        let m = refused(
            &fiducial,
            "flyby.reference_delay_gyr",
            toml::Value::Float(value),
        );
        assert!(
            m.contains("key `flyby.reference_delay_gyr`")
                && m.contains("one of flyby.delays_gyr = [0.0, 0.01, 0.025, 0.05, 0.1, 0.2] Gyr"),
            "{m}"
        );
    }
    assert!(
        refused(
            &fiducial,
            "flyby.reference_delay_gyr",
            toml::Value::Float(1e300)
        )
        .contains("= 1e300:")
    );
    // Control: a delay of the list is taken, and reported, as given.
    let s = fiducial
        .with_override("flyby.reference_delay_gyr", toml::Value::Float(0.1))
        .unwrap();
    assert!((erasure::units::to_gyr(s.flyby.reference_delay) - 0.1).abs() < 1e-15);
}

#[test]
fn a_failed_flyby_orbit_names_its_encounter_and_the_keys_that_help() {
    // A 1e300 M_sun subhalo of r_s = 0.01 kpc: the integrator's first step at t = 0 already
    // fails. Set past the validator, so that a bound on these masses does not hide the failure.
    let mut s = load(None)
        .unwrap()
        .with_overrides(&[
            ("flyby.slow_angles".into(), toml::Value::Integer(1)),
            ("flyby.duration_gyr".into(), toml::Value::Float(2.5)),
            ("flyby.map_masses".into(), toml::Value::Integer(1)),
            ("flyby.map_scale_radii".into(), toml::Value::Integer(1)),
            ("flyby.grid_masses".into(), toml::Value::Integer(1)),
            (
                "flyby.grid_impact_parameters".into(),
                toml::Value::Integer(1),
            ),
            ("flyby.grid_speeds".into(), toml::Value::Integer(1)),
            ("flyby.grid_slow_angles".into(), toml::Value::Integer(1)),
        ])
        .unwrap();
    let mass = 1e300;
    s.flyby.map.mass_min = mass;
    s.flyby.map.mass_max = mass;
    s.flyby.grid.mass_min = mass;
    s.flyby.grid.mass_max = mass;
    s.flyby.subhalo_mass = mass;
    s.flyby.impact_parameter = 0.01;
    // r_s(M) = r_8 (M/1e8)^(1/2) f_s = 0.01 kpc at M = 1e300 M_sun for the flyby and the grid.
    s.subhaloes.scale_radius_factor = 0.01 / (s.subhaloes.scale_radius_at_1e8 * 1e146);
    let messages = [
        (
            erasure::report::flyby(&s).unwrap_err().to_string(),
            "flyby.subhalo_mass_msun",
        ),
        (
            erasure::report::flyby_grid(&s, &|| {})
                .unwrap_err()
                .to_string(),
            "flyby.grid_mass_max_msun",
        ),
        (
            erasure::report::flyby_map(&s, &|| {})
                .unwrap_err()
                .to_string(),
            "flyby.map_mass_max_msun",
        ),
    ];
    for (m, key) in messages {
        for part in [
            "M = 1e300 M_sun",
            "r_s = 1e-2 kpc",
            "slow angle",
            "Gyr",
            key,
            "subhaloes.scale_radius_factor",
            "flyby.tolerance",
        ] {
            let part = if part == "subhaloes.scale_radius_factor" && key.contains("map") {
                "flyby.map_scale_radius_min_kpc"
            } else {
                part
            };
            assert!(m.contains(part), "`{part}` missing from: {m}");
        }
    }
}

#[test]
fn a_failed_kick_response_orbit_names_its_cell_and_the_keys_that_help() {
    // b = 1e-13 kpc and r_s ~ 1e-10 kpc: the encounter lasts less than the step the time
    // resolves (1e-14 t). Set past the validator, as above.
    let mut s = load(None)
        .unwrap()
        .with_overrides(&[
            ("kick_response.masses".into(), toml::Value::Integer(1)),
            (
                "kick_response.impact_parameters".into(),
                toml::Value::Integer(1),
            ),
            ("kick_response.speeds".into(), toml::Value::Integer(1)),
            ("kick_response.samples".into(), toml::Value::Integer(2)),
        ])
        .unwrap();
    s.kick_response.impact_parameter_min = 1e-13;
    s.subhaloes.scale_radius_factor = 1e-10;
    let m = erasure::report::kick_response::kick_response(&s, &|| {})
        .unwrap_err()
        .to_string();
    for part in [
        "M = 1e8 M_sun",
        "b = 1e-13 kpc",
        "u = ",
        "slow angle",
        "kick_response.impact_parameter_min_kpc",
        "subhaloes.scale_radius_factor",
        "kick_response.tolerance",
    ] {
        assert!(m.contains(part), "`{part}` missing from: {m}");
    }
}

#[test]
fn a_fit_without_degrees_of_freedom_has_no_chi2_per_dof() {
    let one_cell = [
        "kick-response",
        "--set",
        "kick_response.masses=1",
        "--set",
        "kick_response.impact_parameters=1",
        "--set",
        "kick_response.speeds=1",
        "--set",
        "kick_response.samples=2",
    ];
    let v = json(&[&one_cell[..], &["--json"]].concat());
    for frame in ["inertial", "galactic_centre"] {
        for fit in v[frame]["adiabatic_fits"].as_array().unwrap() {
            assert!(fit["chi2_per_dof"].is_null(), "{fit}");
            assert_eq!(fit["degrees_of_freedom"], 0, "{fit}");
            let note = fit["chi2_per_dof_note"].as_str().unwrap();
            assert!(note.contains("0 degrees of freedom"), "{note}");
        }
    }
    let out = erasure(&one_cell);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("chi^2/dof = n/a (0 degrees of freedom)"),
        "{text}"
    );
    // Control: two cells, one degree of freedom, a number.
    let mut two_cells = one_cell.to_vec();
    two_cells[4] = "kick_response.impact_parameters=2";
    let v = json(&[&two_cells[..], &["--json"]].concat());
    let fit = &v["inertial"]["adiabatic_fits"][0];
    assert!(fit["chi2_per_dof"].as_f64().is_some(), "{fit}");
    assert_eq!(fit["degrees_of_freedom"], 1, "{fit}");
}
