//! Which response table a calibrated scenario uses (`scenario::response_table`): the shipped
//! table whose host is the scenario's, or the file of `[subhaloes] response_table`; refused, with
//! the keys that differ, when the host is another. A table file written by `erasure
//! kick-response` and used by `analytic` and `run` is tested in `cli/tests/cli/response_tables.rs`.

use erasure::scenario::response_table::{SHIPPED, host_differences};
use erasure::scenario::{Scenario, ScenarioError, load, parse};
use std::path::Path;
use toml::Value;

fn text(v: &str) -> Value {
    Value::String(v.into())
}

/// The key and the "allowed" part of a refusal.
fn refusal(e: ScenarioError) -> (String, String) {
    match e {
        ScenarioError::Invalid { error, .. } => (error.key, error.allowed),
        other => panic!("not a key's refusal: {other}"),
    }
}

fn shipped_scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    load(Some(&path)).unwrap()
}

/// The resolved record of `text`, as the host comparison reads it.
fn resolved(text: &str) -> toml::Table {
    toml::Table::try_from(&parse(text, "host.toml").unwrap().resolved).unwrap()
}

fn set(record: &mut toml::Table, key: &str, value: Value) {
    let (section, name) = key.split_once('.').unwrap();
    record[section]
        .as_table_mut()
        .unwrap()
        .insert(name.into(), value);
}

#[test]
fn the_fiducial_host_takes_the_shipped_analytic_table() {
    let s = parse("[subhaloes]\nresponse = \"calibrated\"\n", "c.toml").unwrap();
    let loaded = s.response_table.as_ref().expect("a table");
    assert_eq!(loaded.source.kind, "shipped");
    assert_eq!(loaded.source.path, "data/kick_response_analytic.json");
    // what the shipped file's provenance and table say
    let json: serde_json::Value = serde_json::from_str(SHIPPED[0].json).unwrap();
    let p = &json["provenance"];
    assert_eq!(
        Some(loaded.source.git_commit.as_str()),
        p["git_commit"].as_str()
    );
    assert_eq!(Some(loaded.source.seed), p["seed"].as_u64());
    let r: Vec<f64> = serde_json::from_value(json["table"]["response_inertial"].clone()).unwrap();
    assert_eq!(loaded.table.response_inertial, r);
    // the impulse has none
    assert!(load(None).unwrap().response_table.is_none());
    // keys that only weigh the encounters, the grid and the seed leave the choice as it is
    let other = parse(
        "seed = 5\n[subhaloes]\nresponse = \"calibrated\"\ndensity_scale = 0.5\n\
         mass_max_msun = 1e9\nwdm_mass_kev = 3.0\nmax_impact_parameter_kpc = 300.0\n\
         einasto_alpha = 0.5\n[kick_response]\nsamples = 8\nmasses = 2\n",
        "other.toml",
    )
    .unwrap();
    assert_eq!(other.response_table, s.response_table);
}

#[test]
fn a_changed_bar_strength_is_refused_naming_the_key_and_both_values() {
    let e = parse(
        "[subhaloes]\nresponse = \"calibrated\"\n[bar]\nstrength = 0.03\n",
        "strong.toml",
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("strong.toml: "), "{e}");
    let (key, allowed) = refusal(e);
    assert_eq!(key, "subhaloes.response");
    for part in [
        "no shipped table",
        "the closest, data/kick_response_analytic.json,",
        "bar.strength = 0.02 in the table, 0.03 here",
        "`erasure kick-response SCENARIO --out T.h5`",
        "subhaloes.response_table = \"T.h5\"",
    ] {
        assert!(allowed.contains(part), "{part:?} missing: {allowed}");
    }
    // that key alone: the strength moves neither v_* nor any other host key
    assert_eq!(allowed.matches(" in the table, ").count(), 1, "{allowed}");
}

/// No Ferrers or printed-bar table is shipped yet: those hosts are refused with the calibrated
/// response until one is (this test then moves to the new table's host).
#[test]
fn the_ferrers_and_printed_bars_have_no_shipped_table_yet() {
    for (file, difference) in [
        (
            "ferrers_bar.toml",
            "bar.model = \"analytic\" in the table, \"ferrers\" here",
        ),
        (
            "as_printed_bar.toml",
            "bar.normalisation = \"corotation\" in the table, \"as_printed\" here",
        ),
    ] {
        let e = shipped_scenario(file)
            .with_override("subhaloes.response", text("calibrated"))
            .unwrap_err();
        let (key, allowed) = refusal(e);
        assert_eq!(key, "subhaloes.response", "{file}");
        assert!(
            allowed.contains("the closest, data/kick_response_analytic.json,")
                && allowed.contains(difference)
                && allowed.contains("erasure kick-response SCENARIO --out T.h5"),
            "{file}: {allowed}"
        );
    }
}

/// The host: resolved values, numbers to 1e-12 relative, a key absent from both records equal,
/// and of `[bar]` only the keys of its model.
#[test]
fn hosts_compare_resolved_values_and_the_bar_of_their_model() {
    let fiducial = resolved("");
    assert!(host_differences(&fiducial, &fiducial).is_empty());
    let keys = |table: &toml::Table, scenario: &toml::Table| -> Vec<String> {
        host_differences(table, scenario)
            .into_iter()
            .map(|d| d.key)
            .collect()
    };
    // v_* is a default derived from other keys: another build's last digit is the same host
    let v = fiducial["subhaloes"]["star_speed_km_s"].as_float().unwrap();
    let mut near = fiducial.clone();
    set(
        &mut near,
        "subhaloes.star_speed_km_s",
        Value::Float(v * (1.0 + 1e-14)),
    );
    assert!(host_differences(&fiducial, &near).is_empty());
    let mut far = fiducial.clone();
    set(
        &mut far,
        "subhaloes.star_speed_km_s",
        Value::Float(v * (1.0 + 1e-9)),
    );
    assert_eq!(keys(&fiducial, &far), ["subhaloes.star_speed_km_s"]);
    // an untapered bar (no value) against a tapered one, both values shown
    let tapered = resolved("[bar]\nvertical_taper_kpc = 0.5\n");
    let d = host_differences(&fiducial, &tapered);
    assert_eq!(d.len(), 1);
    assert_eq!(
        (
            d[0].key.as_str(),
            d[0].table.as_str(),
            d[0].scenario.as_str()
        ),
        ("bar.vertical_taper_kpc", "(absent)", "0.5")
    );
    // the analytic bar's host ignores the ferrers_* keys, the Ferrers bar's the analytic ones
    let analytic_other_ferrers = resolved("[bar]\nferrers_axis_ratio_y = 0.5\n");
    assert!(host_differences(&fiducial, &analytic_other_ferrers).is_empty());
    let ferrers = resolved("[bar]\nmodel = \"ferrers\"\n");
    let ferrers_strong = resolved("[bar]\nmodel = \"ferrers\"\nstrength = 0.03\n");
    assert!(host_differences(&ferrers, &ferrers_strong).is_empty());
    let ferrers_wide = resolved("[bar]\nmodel = \"ferrers\"\nferrers_axis_ratio_y = 0.5\n");
    assert_eq!(keys(&ferrers, &ferrers_wide), ["bar.ferrers_axis_ratio_y"]);
    // every host key, changed alone in a file, is named (v_* follows v0 and Omega_p)
    for (edit, named) in [
        (
            "[galaxy]\ncircular_velocity_km_s = 220.0\n",
            &["galaxy.circular_velocity_km_s", "subhaloes.star_speed_km_s"][..],
        ),
        (
            "[galaxy]\ncore_radius_kpc = 0.2\n",
            &["galaxy.core_radius_kpc", "subhaloes.star_speed_km_s"],
        ),
        (
            "[bar]\npattern_speed_km_s_kpc = 40.0\n",
            &["bar.pattern_speed_km_s_kpc", "subhaloes.star_speed_km_s"],
        ),
        ("[bar]\nscale_length_kpc = 2.0\n", &["bar.scale_length_kpc"]),
        (
            "[resonance]\nn_r = 1\n",
            &["resonance.n_r", "subhaloes.star_speed_km_s"],
        ),
        (
            "[subhaloes]\nprofile = \"hernquist\"\n",
            &["subhaloes.profile", "subhaloes.scale_radius_at_1e8_kpc"],
        ),
        (
            "[subhaloes]\nscale_radius_factor = 0.5\n",
            &["subhaloes.scale_radius_factor"],
        ),
        (
            "[subhaloes]\nvelocity_dispersion_km_s = 150.0\n",
            &["subhaloes.velocity_dispersion_km_s"],
        ),
        (
            "[kick_response]\nspeed_offset_km_s = 5.0\n",
            &["kick_response.speed_offset_km_s"],
        ),
    ] {
        assert_eq!(keys(&fiducial, &resolved(edit)), named, "{edit}");
    }
}

#[test]
fn a_response_table_needs_the_calibrated_response_and_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    // without `calibrated` the key is refused, whatever the file
    let e = parse("[subhaloes]\nresponse_table = \"t.h5\"\n", "i.toml").unwrap_err();
    let (key, allowed) = refusal(e);
    assert_eq!(key, "subhaloes.response_table");
    assert!(
        allowed.contains("subhaloes.response = \"calibrated\""),
        "{allowed}"
    );
    // a missing file, named by the key and its path; a relative path in a file is the file's
    // directory's, one given by an override the working directory's
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        "[subhaloes]\nresponse = \"calibrated\"\nresponse_table = \"missing.h5\"\n",
    )
    .unwrap();
    let (key, allowed) = refusal(load(Some(&file)).unwrap_err());
    assert_eq!(key, "subhaloes.response_table");
    let missing = dir.path().join("missing.h5");
    assert!(
        allowed.contains(&format!("{}: no such file", missing.display())),
        "{allowed}"
    );
    let e = load(None)
        .unwrap()
        .with_overrides(&[
            ("subhaloes.response".into(), text("calibrated")),
            ("subhaloes.response_table".into(), text("missing.h5")),
        ])
        .unwrap_err();
    let here = std::path::absolute("missing.h5").unwrap();
    let (_, allowed) = refusal(e);
    assert!(
        allowed.contains(&format!("{}: no such file", here.display())),
        "{allowed}"
    );
    // an ill-shaped file: not HDF5 (by its name), a JSON without the report's provenance
    for (name, contents, reason) in [
        ("t.h5", "not a table", "not an HDF5 file"),
        ("t.json", "{\"table\": 1}", "missing field `provenance`"),
        (
            "empty.json",
            "",
            "not the JSON of `erasure kick-response --json`",
        ),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, contents).unwrap();
        let e = parse(
            &format!(
                "[subhaloes]\nresponse = \"calibrated\"\nresponse_table = {:?}\n",
                path.to_str().unwrap()
            ),
            "bad.toml",
        )
        .unwrap_err();
        let (key, allowed) = refusal(e);
        assert_eq!(key, "subhaloes.response_table", "{name}");
        assert!(
            allowed.contains(&path.display().to_string()) && allowed.contains(reason),
            "{name}: {allowed}"
        );
    }
}
