//! Scenario overrides (issue 7 item 2): `--set KEY=VALUE` is editing the file. The JSON of a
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
