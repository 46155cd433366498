//! Defaults that follow other keys (r_s at 1e8 M_sun follows the profile, v_* the resonance, the
//! output interval the duration, the rare-event class's mass_max the population's): a shipped
//! scenario that wrote such a key out would pin it, so that `--set` on the key it follows (or the
//! embedded fiducial scenario in a figure variant) would keep the pinned value while the same
//! edit of an empty file moves it. These tests hold every shipped scenario and every scenario
//! variant of the figures and of `validation/REPORT.md` to the same edit of the file's text.

use erasure::report::figures::rare::rare_event_overrides;
use erasure::report::variants::mc_run_sets;
use erasure::report::variants::{AnalyticVariantSets, validation_variant_sets};
use erasure::scenario::{
    FIDUCIAL_TOML, HERNQUIST_SCALE_RADIUS_AT_1E8, PLUMMER_SCALE_RADIUS_AT_1E8, Scenario,
    ScenarioError, load, parse,
};
use std::path::{Path, PathBuf};
use toml::Value;

/// Every default that follows another key: (its key, a key it follows, values of that key that
/// move it). Keys are `section.key`.
fn dependent_defaults() -> Vec<(&'static str, &'static str, Vec<Value>)> {
    let text = |s: &str| Value::String(s.into());
    vec![
        (
            "subhaloes.scale_radius_at_1e8_kpc",
            "subhaloes.profile",
            vec![text("hernquist"), text("plummer")],
        ),
        (
            "subhaloes.star_speed_km_s",
            "galaxy.circular_velocity_km_s",
            vec![Value::Float(200.0)],
        ),
        (
            "subhaloes.star_speed_km_s",
            "bar.pattern_speed_km_s_kpc",
            vec![Value::Float(40.0)],
        ),
        (
            "ensemble.output_interval_myr",
            "ensemble.duration_gyr",
            vec![Value::Float(0.2)],
        ),
        (
            "rare_events.mass_max_msun",
            "subhaloes.mass_max_msun",
            vec![Value::Float(5e9)],
        ),
    ]
}

fn shipped() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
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

/// `text` with each `section.key` set to its value, as a user edits the file (the comments go;
/// they mean nothing).
fn edited(text: &str, edits: &[(&str, Value)]) -> String {
    let mut table: toml::Table = text.parse().expect("a shipped scenario is valid TOML");
    for (key, value) in edits {
        let (section, name) = key.split_once('.').expect("section.key");
        table
            .entry(section)
            .or_insert_with(|| Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a section")
            .insert(name.to_string(), value.clone());
    }
    toml::to_string(&table).unwrap()
}

/// `text` without the line of `section.key`, i.e. with that key at its default.
fn without(text: &str, key: &str) -> String {
    let mut table: toml::Table = text.parse().expect("a shipped scenario is valid TOML");
    let (section, name) = key.split_once('.').expect("section.key");
    if let Some(t) = table.get_mut(section).and_then(Value::as_table_mut) {
        t.remove(name);
    }
    toml::to_string(&table).unwrap()
}

fn resolved(scenario: &Scenario, key: &str) -> serde_json::Value {
    let (section, name) = key.split_once('.').unwrap();
    scenario.resolved_json()[section][name].clone()
}

fn parsed(text: &str) -> Scenario {
    meaning(parse(text, "edited.toml").unwrap_or_else(|e| panic!("{e}\n{text}")))
}

/// The list above is not stale: each edit moves its dependent key in a file that leaves it unset.
#[test]
fn each_listed_dependent_default_moves_with_the_key_it_follows() {
    for (dependent, follows, values) in dependent_defaults() {
        // a class the default hybrid sampler can hold (`scenarios/rare_events.toml`)
        let base = "[ensemble]\nweak_kick_limit = 0.005\n[rare_events]\n";
        for value in values {
            let before = resolved(&parsed(base), dependent);
            let after = resolved(
                &parsed(&edited(base, &[(follows, value.clone())])),
                dependent,
            );
            // "plummer" is the default profile: it moves r_s only from a Hernquist file
            let from = edited(
                base,
                &[("subhaloes.profile", Value::String("hernquist".into()))],
            );
            let moved = before != after
                || resolved(&parsed(&from), dependent)
                    != resolved(
                        &parsed(&edited(&from, &[(follows, value.clone())])),
                        dependent,
                    );
            assert!(moved, "{follows} = {value} leaves {dependent} at {before}");
        }
    }
}

/// For every shipped scenario (and the embedded copy of the fiducial one), overriding a key that
/// a default follows gives the scenario of the file's text edited the same way, and that is the
/// scenario of the text with the dependent key unset: no shipped file pins a dependent default.
#[test]
fn overriding_a_followed_key_in_a_shipped_scenario_equals_editing_its_file() {
    let mut files: Vec<(String, String, Scenario)> = shipped()
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            let scenario = load(Some(&path)).unwrap();
            (path.display().to_string(), text, scenario)
        })
        .collect();
    files.push((
        "<embedded fiducial>".into(),
        FIDUCIAL_TOML.into(),
        load(None).unwrap(),
    ));
    assert!(files.len() >= 8, "only {} shipped scenarios", files.len());
    for (name, text, scenario) in &files {
        for (dependent, follows, values) in dependent_defaults() {
            for value in values {
                let edit = [(follows, value.clone())];
                let overridden = meaning(
                    scenario
                        .with_override(follows, value.clone())
                        .unwrap_or_else(|e| panic!("{name}: {follows} = {value}: {e}")),
                );
                assert_eq!(
                    overridden,
                    parsed(&edited(text, &edit)),
                    "{name}: --set {follows}={value} differs from editing the file"
                );
                let unpinned = parsed(&edited(&without(text, dependent), &edit));
                assert_eq!(
                    resolved(&overridden, dependent),
                    resolved(&unpinned, dependent),
                    "{name} pins {dependent}, so {follows} = {value} does not move it"
                );
                assert_eq!(overridden, unpinned, "{name}: {follows} = {value}");
            }
        }
    }
}

/// Every scenario variant the figures and the validation report build from the embedded
/// fiducial scenario is the fiducial file edited the same way, and the same edit of an empty
/// file (which the fiducial file equals); the profile figure's labels state the r_s its
/// variants have.
#[test]
fn every_figure_and_report_variant_is_the_fiducial_file_edited_the_same_way() {
    let base = load(None).unwrap();
    let analytic = AnalyticVariantSets::new();
    let mut sets: Vec<(String, Vec<(String, Value)>)> = Vec::new();
    let owned = |v: &[(&str, Value)]| -> Vec<(String, Value)> {
        v.iter().map(|(k, x)| (k.to_string(), x.clone())).collect()
    };
    for (label, o) in analytic.all() {
        sets.push((format!("analytic figure: {label}"), owned(o)));
    }
    for (label, o) in mc_run_sets() {
        sets.push((format!("Monte Carlo figure: {label}"), owned(&o)));
    }
    for o in validation_variant_sets() {
        sets.push(("validation row".into(), owned(&o)));
    }
    sets.push((
        "rare-event figure".into(),
        rare_event_overrides(&base).unwrap(),
    ));
    assert!(sets.iter().any(|(_, o)| {
        o.iter()
            .any(|(k, v)| k == "subhaloes.profile" && v.as_str() == Some("hernquist"))
    }));
    for (label, overrides) in &sets {
        let edits: Vec<(&str, Value)> = overrides
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        let variant = match base.with_overrides(overrides) {
            Ok(variant) => meaning(variant),
            // A variant loading refuses (the calibrated response of a host with no shipped
            // table yet, whose validation row says so) is refused by the same edit of the
            // file's text, for the same key.
            Err(refused) => {
                let key = |e: ScenarioError| match e {
                    ScenarioError::Invalid { error, .. } => error.key,
                    other => panic!("{label}: {other}"),
                };
                let want = key(refused);
                for text in [FIDUCIAL_TOML, ""] {
                    let got = parse(&edited(text, &edits), "edited.toml").unwrap_err();
                    assert_eq!(key(got), want, "{label}: {overrides:?}");
                }
                continue;
            }
        };
        assert_eq!(
            variant,
            parsed(&edited(FIDUCIAL_TOML, &edits)),
            "{label}: {overrides:?}"
        );
        assert_eq!(
            variant,
            parsed(&edited("", &edits)),
            "{label}: {overrides:?}"
        );
    }
    for (label, overrides) in &analytic.profiles {
        let r8 = base
            .with_overrides(&owned(overrides))
            .unwrap()
            .subhaloes
            .scale_radius_at_1e8;
        let stated = if label.contains("r_s = 1.05 kpc") {
            HERNQUIST_SCALE_RADIUS_AT_1E8
        } else {
            assert!(label.contains("r_s = 1.62 kpc"), "{label}");
            PLUMMER_SCALE_RADIUS_AT_1E8
        };
        assert_eq!(r8, stated, "{label}");
    }
}
