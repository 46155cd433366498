//! The scenario key tables of `docs/scenario_keys.md` state the defaults the program uses
//! (defaults from one source). The source is `RawScenario::with_defaults` (an empty file); the
//! key tables and `scenarios/fiducial.toml` (checked in `tests/physics/scenario_files.rs`) must say the same.
//! Every row of every key table is checked: a default written as a number, a `10^x` or `a/b`, a
//! quoted string or a list must equal the resolved value; "absent ..." must be a key without a
//! value; the two defaults that follow other keys are named here and checked by what they say.

use erasure::scenario::parse;

/// `(section, key, default cell)` of every key-table row, sections from the `[section]` lines
/// above the tables (`None` before the first: the top level).
fn readme_rows() -> Vec<(Option<String>, String, String)> {
    let readme = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/scenario_keys.md"
    ))
    .unwrap();
    let start = readme
        .find("# Scenario keys")
        .expect("docs/scenario_keys.md has its title");
    let mut section = None;
    let mut rows = Vec::new();
    for line in readme[start..].lines().skip(1) {
        if line.starts_with('#') {
            break;
        }
        if let Some(rest) = line.strip_prefix("`[")
            && let Some((name, _)) = rest.split_once("]`")
        {
            section = Some(name.to_string());
            continue;
        }
        let cells: Vec<&str> = line.split(" | ").map(str::trim).collect();
        if cells.len() >= 4 && cells[0].starts_with("| `") {
            let key = cells[0].trim_start_matches("| `").trim_end_matches('`');
            rows.push((section.clone(), key.to_string(), cells[1].to_string()));
        }
    }
    rows
}

/// The number a default cell writes, if it is one: `230`, `1e-12`, `10^9.15`, `1/3.5`.
fn number(cell: &str) -> Option<f64> {
    if let Some(exponent) = cell.strip_prefix("10^") {
        return exponent.parse::<f64>().ok().map(|e| 10f64.powf(e));
    }
    if let Some((a, b)) = cell.split_once('/') {
        return Some(a.trim().parse::<f64>().ok()? / b.trim().parse::<f64>().ok()?);
    }
    cell.parse().ok()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn readme_key_tables_state_the_programs_defaults() {
    let defaults = parse("", "<empty>").unwrap().resolved_json();
    let rows = readme_rows();
    assert!(
        rows.len() >= 60,
        "only {} key rows found in docs/scenario_keys.md",
        rows.len()
    );
    let mut checked = 0;
    for (section, key, cell) in &rows {
        let value = match section {
            None => &defaults[key.as_str()],
            Some(s) => &defaults[s.as_str()][key.as_str()],
        };
        let place = format!(
            "{}.{key} (docs/scenario_keys.md: {cell})",
            section.as_deref().unwrap_or("")
        );
        assert!(
            defaults
                .get(section.as_deref().unwrap_or(key.as_str()))
                .is_some(),
            "{place}: no such key in the program"
        );
        match (section.as_deref(), key.as_str()) {
            // The defaults that follow other keys: said in words, checked by what they say.
            (Some("subhaloes"), "scale_radius_at_1e8_kpc") => {
                assert!(
                    cell.starts_with("1.62 (Plummer), 1.05 (Hernquist)"),
                    "{place}"
                );
                assert_eq!(value.as_f64(), Some(1.62), "{place}");
                let hernquist = parse("[subhaloes]\nprofile = \"hernquist\"\n", "h").unwrap();
                assert_eq!(hernquist.subhaloes.scale_radius_at_1e8, 1.05, "{place}");
            }
            (Some("ensemble"), "output_interval_myr") => {
                assert!(
                    cell.starts_with("min(250, `duration_gyr` x 1000)"),
                    "{place}"
                );
                assert_eq!(value.as_f64(), Some(250.0), "{place}");
                let short = parse("[ensemble]\nduration_gyr = 0.2\n", "short").unwrap();
                assert!(
                    close(
                        erasure::units::to_gyr(short.ensemble.output_interval) * 1e3,
                        200.0
                    ),
                    "{place}"
                );
            }
            (Some("kick_response"), "max_samples") => {
                assert!(cell.starts_with("16 x `samples`"), "{place}");
                assert_eq!(value.as_f64(), Some(16.0 * 64.0), "{place}");
                let few = parse("[kick_response]\nsamples = 5\n", "few").unwrap();
                assert_eq!(few.kick_response.max_samples, 80, "{place}");
            }
            (Some("subhaloes"), "star_speed_km_s") => {
                assert!(cell.starts_with("v_c(r_res) (229.97"), "{place}");
                assert!((value.as_f64().unwrap() - 229.97).abs() < 0.005, "{place}");
            }
            _ if cell.starts_with("absent") => assert!(value.is_null(), "{place}: {value}"),
            _ if cell.starts_with("`\"") => {
                let text = cell.trim_matches('`').trim_matches('"');
                assert_eq!(value.as_str(), Some(text), "{place}");
            }
            _ if cell.starts_with('[') => {
                let listed: Vec<f64> = cell
                    .trim_matches(|c| c == '[' || c == ']')
                    .split(',')
                    .map(|x| x.trim().parse().unwrap())
                    .collect();
                let program: Vec<f64> = value
                    .as_array()
                    .unwrap_or_else(|| panic!("{place}: not a list: {value}"))
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                assert_eq!(listed, program, "{place}");
            }
            _ => {
                let stated = number(cell).unwrap_or_else(|| panic!("{place}: not a number"));
                let program = value
                    .as_f64()
                    .unwrap_or_else(|| panic!("{place}: the program has {value}"));
                assert!(close(stated, program), "{place}: the program has {program}");
            }
        }
        checked += 1;
    }
    assert_eq!(checked, rows.len());
    // And every key the program has is in docs/scenario_keys.md.
    for (section, keys) in defaults.as_object().unwrap() {
        let listed = |key: &str, in_section: Option<&str>| {
            rows.iter()
                .any(|(s, k, _)| k == key && s.as_deref() == in_section)
        };
        match keys.as_object() {
            None => assert!(
                listed(section, None),
                "`{section}` missing from docs/scenario_keys.md"
            ),
            Some(keys) => {
                for key in keys.keys() {
                    assert!(
                        listed(key, Some(section)),
                        "`[{section}] {key}` missing from the key tables of docs/scenario_keys.md"
                    );
                }
            }
        }
    }
}
