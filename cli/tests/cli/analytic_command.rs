//! `erasure analytic`: the JSON interface, its agreement with the library, and the paper's
//! Table `tab:resonances`; the bars side by side and the Ferrers bar's
//! resonance (docs/design.md 2.6).

use erasure::report::analytic::{cumulative_masses, half_width_ratios};
use erasure::report::paper::{TABLE1_HALF_WIDTH_RATIOS, TABLE1_RESONANCES};
use erasure::scenario::{Scenario, load, parse};
use erasure::units;
use serde_json::Value;
use std::collections::BTreeSet;
use std::process::{Command, Output};

fn erasure(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_erasure"))
        .args(args)
        .output()
        .expect("the erasure binary runs")
}

fn analytic_json(args: &[&str]) -> Value {
    let mut all = vec!["analytic", "--json"];
    all.extend_from_slice(args);
    let out = erasure(&all);
    assert!(
        out.status.success(),
        "erasure {all:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn keys(value: &Value) -> BTreeSet<&str> {
    value
        .as_object()
        .expect("a JSON object")
        .keys()
        .map(String::as_str)
        .collect()
}

fn set<'a>(names: &[&'a str]) -> BTreeSet<&'a str> {
    names.iter().copied().collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn json_has_exactly_the_documented_keys() {
    let json = analytic_json(&[]);
    assert_eq!(
        keys(&json),
        set(&[
            // One provenance in every output, the model in words, the erasure mass.
            "provenance",
            "scenario_source",
            "description",
            "bar_age_gyr",
            "erasure_mass_msun",
            "scenario",
            "resonance",
            "half_width_ratios",
            "population",
            "cumulative",
            // The bars side by side.
            "bars",
            // The tidal D_II beside the fixed-centre one.
            "tidal",
            // Where D_II comes from, by impact-parameter band.
            "d_ii_share_by_impact_parameter",
            // The calibrated kicks' table (null with the impulse).
            "response_table",
        ])
    );
    assert_eq!(
        keys(&json["resonance"]),
        set(&[
            "n_r",
            "n_phi",
            "radius_kpc",
            "radius_exact_kpc",
            "circular_velocity_km_s",
            "alpha_per_kpc2",
            "epsilon_km2_s2",
            "half_width_kpc_km_s",
            "libration_period_gyr",
        ])
    );
    assert_eq!(
        keys(&json["population"]),
        set(&[
            "local_density_per_kpc3",
            "radial_density_per_kpc3",
            "velocity_integral_s_per_km",
            "mean_relative_speed_km_s",
            "encounter_rate_per_myr",
            "impact_integral_at_1e8",
            "mass_min_msun",
            "mass_max_msun",
        ])
    );
    let cumulative = json["cumulative"].as_array().expect("an array");
    for point in cumulative {
        assert_eq!(
            keys(point),
            set(&[
                "mass_max_msun",
                "d_ii_kpc2_km2_s2_per_gyr",
                "t_diff_gyr",
                "delta",
                "delta_i_rms_8gyr_kpc_km_s",
            ])
        );
    }
    let ratios = json["half_width_ratios"].as_array().expect("an array");
    assert_eq!(ratios.len(), TABLE1_RESONANCES.len());
    for ratio in ratios {
        assert!(keys(ratio).is_superset(&set(&["n_r", "n_phi", "ratio"])));
    }
    for row in json["bars"].as_array().expect("an array") {
        assert_eq!(keys(row), set(&BAR_ROW_KEYS));
    }
    // The scenario is the resolved one: every section, external-unit keys.
    assert_eq!(json["scenario"], load(None).unwrap().resolved_json());
}

const BAR_ROW_KEYS: [&str; 21] = [
    "bar",
    "scenario_bar",
    "provenance",
    "ferrers_mass_msun",
    "ferrers_semi_major_axis_kpc",
    "ferrers_axis_ratio_y",
    "ferrers_axis_ratio_z",
    "fit_relative_rms_residual",
    "fitted_to_normalisation",
    "radius_kpc",
    "circular_velocity_km_s",
    "alpha_per_kpc2",
    "epsilon_km2_s2",
    "half_width_kpc_km_s",
    "libration_period_gyr",
    "mass_max_msun",
    "d_ii_kpc2_km2_s2_per_gyr",
    "t_diff_below_1e8_msun_gyr",
    "t_diff_gyr",
    "delta",
    "unavailable",
];

/// The JSON's numbers are the physics library's, converted to the units the key names, and the
/// whole object (provenance aside) is `serde_json` of `report::analytic`'s struct.
fn assert_json_matches_library(json: &Value, scenario: &Scenario) {
    let num = |v: &Value| v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    let resonance = scenario.resonance().unwrap();
    let res = &json["resonance"];
    assert_eq!(res["n_r"], resonance.order.n_r);
    assert_eq!(res["n_phi"], resonance.order.n_phi);
    assert!(close(num(&res["radius_kpc"]), resonance.radius));
    assert!(close(num(&res["radius_exact_kpc"]), resonance.radius_exact));
    assert!(close(num(&res["alpha_per_kpc2"]), resonance.alpha.abs()));
    assert!(close(num(&res["epsilon_km2_s2"]), resonance.epsilon));
    assert!(close(
        num(&res["half_width_kpc_km_s"]),
        resonance.half_width()
    ));
    assert!(close(
        num(&res["libration_period_gyr"]),
        units::to_gyr(resonance.libration_period())
    ));
    let pop = &json["population"];
    let population = scenario.population();
    let r = resonance.radius;
    assert!(close(
        num(&pop["local_density_per_kpc3"]),
        population.local_number_density(r)
    ));
    assert!(close(
        num(&pop["radial_density_per_kpc3"]),
        population.radial.density(r)
    ));
    assert!(close(
        num(&pop["encounter_rate_per_myr"]),
        units::per_time_unit_to_per_myr(population.encounter_rate(r))
    ));
    assert!(close(
        num(&pop["mean_relative_speed_km_s"]),
        population.velocities.mean_speed()
    ));
    let cumulative = json["cumulative"].as_array().unwrap();
    let masses = cumulative_masses(scenario.subhaloes.mass_min, scenario.subhaloes.mass_max);
    assert_eq!(cumulative.len(), masses.len());
    for (point, &mass_max) in cumulative.iter().zip(&masses) {
        let d = erasure::diffusion::diffusion_coefficient(&resonance, &population, mass_max);
        assert!(close(num(&point["mass_max_msun"]), mass_max));
        assert!(close(
            num(&point["d_ii_kpc2_km2_s2_per_gyr"]),
            units::per_time_unit_to_per_gyr(d)
        ));
        // t_diff and Delta follow from D_II and the resonance by the paper's definitions.
        let half_width = resonance.half_width();
        let t_diff = (2.0 * half_width).powi(2) / (2.0 * d);
        assert!(close(num(&point["t_diff_gyr"]), units::to_gyr(t_diff)));
        let delta = 4.0 / std::f64::consts::PI * resonance.libration_period() / t_diff;
        assert!(close(num(&point["delta"]), delta));
        let rms = (2.0 * d * units::from_gyr(8.0)).sqrt();
        assert!(close(num(&point["delta_i_rms_8gyr_kpc_km_s"]), rms));
    }
    // The command prints the library's report and nothing else (serde_json's float_roundtrip
    // makes the comparison exact).
    let mut printed = json.clone();
    printed.as_object_mut().unwrap().remove("provenance");
    let library = serde_json::to_value(erasure::report::analytic(scenario).unwrap()).unwrap();
    assert_eq!(printed, library);
}

#[test]
fn json_numbers_are_the_librarys_for_the_fiducial_scenario() {
    let json = analytic_json(&[]);
    assert_json_matches_library(&json, &load(None).unwrap());
}

#[test]
fn json_numbers_are_the_librarys_for_every_shipped_scenario() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 6);
    for path in paths {
        let json = analytic_json(&[path.to_str().unwrap()]);
        assert_json_matches_library(&json, &load(Some(&path)).unwrap());
    }
}

/// An independent root of t_diff(<M) = t_age: geometric bisection on the cumulative D_II of the
/// physics library, written here without the report's code, to 1e-6 in ln M.
fn independent_erasure_mass(scenario: &Scenario) -> Option<f64> {
    let res = scenario.resonance().unwrap();
    let pop = scenario.population();
    let t_diff_gyr = |m: f64| {
        let d = erasure::diffusion::diffusion_coefficient(&res, &pop, m);
        units::to_gyr((2.0 * res.half_width()).powi(2) / (2.0 * d))
    };
    let (mut lo, mut hi) = (
        scenario.subhaloes.mass_min * 1.0001,
        scenario.subhaloes.mass_max,
    );
    if t_diff_gyr(hi) > 8.0 {
        return None;
    }
    assert!(t_diff_gyr(lo) > 8.0, "the root is not bracketed");
    while (hi / lo).ln() > 1e-6 {
        let mid = (lo * hi).sqrt();
        if t_diff_gyr(mid) > 8.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    Some((lo * hi).sqrt())
}

#[test]
fn erasure_mass_is_null_for_the_fiducial_bar_and_near_1e8_for_the_printed_one() {
    // docs/design.md 2.4: with the consistent (corotation) bar the paper's own formulae give
    // t_diff(<1e10 M_sun) far above the 8 Gyr bar age, so no mass erases co-rotation; the printed
    // bar formula puts the crossing near 1e8 M_sun (the paper's headline).
    let fiducial = analytic_json(&[]);
    assert_eq!(fiducial["bar_age_gyr"], 8.0);
    assert!(
        fiducial["erasure_mass_msun"].is_null(),
        "{}",
        fiducial["erasure_mass_msun"]
    );
    assert_eq!(independent_erasure_mass(&load(None).unwrap()), None);

    let path = scenario_path("as_printed_bar.toml");
    let printed = analytic_json(&[&path]);
    let mass = num(&printed["erasure_mass_msun"]);
    let independent = independent_erasure_mass(&load(Some(std::path::Path::new(&path))).unwrap())
        .expect("the printed bar erases co-rotation below 1e10 M_sun");
    // Both roots are converged far below 1e-5 relative; they differ only by bisection ends.
    assert!(
        (mass / independent - 1.0).abs() < 1e-5,
        "{mass} vs {independent}"
    );
    assert!((mass / 1.1e8 - 1.0).abs() < 0.01, "{mass}");
    // It is a root: t_diff at the mass is the bar age (the last cumulative point below it has
    // t_diff above 8 Gyr, the first above it below).
    for point in printed["cumulative"].as_array().unwrap() {
        let (m, t) = (num(&point["mass_max_msun"]), num(&point["t_diff_gyr"]));
        assert_eq!(
            m < mass,
            t > 8.0,
            "M = {m}: t_diff = {t} Gyr, erasure mass {mass}"
        );
    }
    // The text table states the same number.
    let out = erasure(&["analytic", &path]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains(&format!(
            "at M = {} M_sun",
            erasure::report::format::number(mass, 3)
        )),
        "{text}"
    );
}

#[test]
fn cumulative_table_has_one_point_per_half_decade_from_1e6_to_mass_max() {
    let json = analytic_json(&[]);
    let masses: Vec<f64> = json["cumulative"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["mass_max_msun"].as_f64().unwrap())
        .collect();
    assert_eq!(masses.len(), 9);
    // Relative tolerances throughout: 10^(k/2) for odd k is a product of roundings, and the
    // printed JSON need not give back the same last bit on every platform.
    for (k, m) in masses.iter().enumerate() {
        assert!(close(m.log10(), 6.0 + 0.5 * k as f64), "{m}");
    }
    assert!(close(*masses.last().unwrap(), 1e10));
    // Counting more subhaloes can only add to D_II.
    let d: Vec<f64> = json["cumulative"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["d_ii_kpc2_km2_s2_per_gyr"].as_f64().unwrap())
        .collect();
    assert!(d.windows(2).all(|w| w[1] > w[0]), "{d:?}");
    // An off-grid mass_max ends the table, and masses at or below mass_min are left out.
    assert!(close(*cumulative_masses(1e5, 2e9).last().unwrap(), 2e9));
    let above_min = cumulative_masses(1e7, 1e8);
    assert_eq!(above_min.len(), 2);
    assert!(
        close(above_min[0], 10f64.powf(7.5)) && close(above_min[1], 1e8),
        "{above_min:?}"
    );
}

#[test]
fn table_output_succeeds_and_labels_its_units() {
    let out = erasure(&["analytic"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for label in [
        "<embedded fiducial>",
        "kpc km/s",
        "(km/s)^2",
        "Gyr",
        "kpc^-3",
        "s/km",
        "per Myr",
    ] {
        assert!(text.contains(label), "`{label}` missing from:\n{text}");
    }
}

#[test]
fn bad_scenario_exits_non_zero_naming_the_file_and_key() {
    let dir = std::env::temp_dir().join(format!("erasure-analytic-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[subhaloes]\nmass_min_msun = -1.0\n").unwrap();
    let out = erasure(&["analytic", "--json", path.to_str().unwrap()]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success());
    assert!(
        out.stdout.is_empty(),
        "nothing on stdout when the scenario is bad"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("subhaloes.mass_min_msun"),
        "{err}"
    );
}

/// Table `tab:resonances` as printed: Omega_p, then Delta I_half / Delta I_CR for n_r = 0..3.
const TABLE1: [(f64, [f64; 4]); 3] = TABLE1_HALF_WIDTH_RATIOS;

fn ratios_at(pattern_speed: f64, normalisation: &str) -> Vec<f64> {
    let text = format!(
        "[bar]\npattern_speed_km_s_kpc = {pattern_speed}\nnormalisation = \"{normalisation}\"\n"
    );
    half_width_ratios(&parse(&text, "table1.toml").unwrap())
        .unwrap()
        .iter()
        .map(|h| h.ratio)
        .collect()
}

#[test]
fn half_width_ratios_follow_the_flat_curve_closed_form() {
    // For r >> r_core: Delta I_half^2 = 4 eps/|alpha| with |alpha| = n_phi (n_phi + sqrt2 n_r) v0^2/(r v0)^2
    // and eps ~ r^2/(r + r_b)^5, and r/r_CR = 1 + n_r/sqrt2 = (n_phi + sqrt2 n_r)/n_phi, so
    // ratio^2 = (r/r_CR)^3 ((r_CR + r_b)/(r + r_b))^5. The 0.1 kpc core shifts this by < 1e-3.
    for (pattern_speed, _) in TABLE1 {
        let r_cr = 230.0 / pattern_speed;
        for (n_r, ratio) in ratios_at(pattern_speed, "corotation").iter().enumerate() {
            let r = r_cr * (1.0 + n_r as f64 / 2f64.sqrt());
            let closed = ((r / r_cr).powi(3) * ((r_cr + 1.6) / (r + 1.6)).powi(5)).sqrt();
            assert!(
                (ratio - closed).abs() < 1e-3,
                "Omega_p {pattern_speed}, n_r {n_r}"
            );
        }
    }
}

#[test]
fn half_width_ratios_do_not_depend_on_the_bar_normalisation() {
    for (pattern_speed, _) in TABLE1 {
        let (a, b) = (
            ratios_at(pattern_speed, "corotation"),
            ratios_at(pattern_speed, "as_printed"),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12, "{a:?} {b:?}");
        }
    }
}

#[test]
fn half_width_ratios_reproduce_table_1_to_the_printed_two_digits() {
    for (pattern_speed, printed) in TABLE1 {
        let computed = ratios_at(pattern_speed, "corotation");
        for (n_r, (c, p)) in computed.iter().zip(printed).enumerate() {
            if pattern_speed == 40.0 && n_r == 1 {
                // The one printed value we do not reproduce: the OLR at Omega_p = 40 km/s/kpc is
                // 0.742 (0.7419 with r_core = 0, 0.7420 with the exact radius), which rounds to
                // 0.74, not the printed 0.75. Its neighbours at 35 and 45 agree, so we take it for
                // a rounding or transcription slip in the table.
                assert!((c - 0.742).abs() < 0.0005 && (c - p).abs() < 0.01, "{c}");
                continue;
            }
            assert!(
                (c - p).abs() <= 0.005 + 1e-9,
                "Omega_p {pattern_speed}, n_r {n_r}: computed {c:.4}, printed {p}"
            );
        }
    }
}

fn bar_row<'a>(json: &'a Value, bar: &str) -> &'a Value {
    json["bars"]
        .as_array()
        .unwrap()
        .iter()
        .find(|row| row["bar"] == bar)
        .unwrap_or_else(|| panic!("no `{bar}` row in bars"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The row's resonance numbers are those of a main `resonance` block.
fn assert_row_is_resonance_block(row: &Value, res: &Value) {
    for key in [
        "radius_kpc",
        "alpha_per_kpc2",
        "epsilon_km2_s2",
        "half_width_kpc_km_s",
        "libration_period_gyr",
    ] {
        assert!(
            close(num(&row[key]), num(&res[key])),
            "{key}: {row} vs {res}"
        );
    }
}

fn scenario_path(name: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn bars_compare_both_normalisations_and_both_ferrers_bars_marking_the_scenarios_own() {
    let json = analytic_json(&[]);
    let rows = json["bars"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["bar"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "analytic_corotation",
            "analytic_as_printed",
            "ferrers",
            "ferrers_fitted"
        ]
    );
    // The fiducial scenario's own bar is the corotation-normalised analytic one, and its row is
    // the main resonance block, its D_II(<mass_max) the last cumulative point's and its
    // t_diff(<1e8) the cumulative point at 1e8.
    let own: Vec<&str> = rows
        .iter()
        .filter(|r| r["scenario_bar"] == true)
        .map(|r| r["bar"].as_str().unwrap())
        .collect();
    assert_eq!(own, ["analytic_corotation"]);
    let corotation = bar_row(&json, "analytic_corotation");
    assert_row_is_resonance_block(corotation, &json["resonance"]);
    let cumulative = json["cumulative"].as_array().unwrap();
    let last = cumulative.last().unwrap();
    for (row_key, point_key) in [
        ("d_ii_kpc2_km2_s2_per_gyr", "d_ii_kpc2_km2_s2_per_gyr"),
        ("t_diff_gyr", "t_diff_gyr"),
        ("delta", "delta"),
    ] {
        assert!(
            close(num(&corotation[row_key]), num(&last[point_key])),
            "{row_key}"
        );
    }
    let at_1e8 = cumulative
        .iter()
        .find(|p| close(num(&p["mass_max_msun"]), 1e8))
        .unwrap();
    assert!(close(
        num(&corotation["t_diff_below_1e8_msun_gyr"]),
        num(&at_1e8["t_diff_gyr"])
    ));
    // The as_printed row is what the as_printed scenario's own resonance block says.
    let printed = analytic_json(&[&scenario_path("as_printed_bar.toml")]);
    assert_row_is_resonance_block(bar_row(&json, "analytic_as_printed"), &printed["resonance"]);
    // Every row's t_diff and Delta follow from its own Delta I_half, tau_lib and D_II by the
    // paper's definitions (eqs. t_diff and Delta), whichever bar gave them.
    for row in rows {
        let d_per_gyr = num(&row["d_ii_kpc2_km2_s2_per_gyr"]);
        let t_diff_gyr = (2.0 * num(&row["half_width_kpc_km_s"])).powi(2) / (2.0 * d_per_gyr);
        assert!(close(num(&row["t_diff_gyr"]), t_diff_gyr), "{row}");
        let delta = 4.0 / std::f64::consts::PI * num(&row["libration_period_gyr"]) / t_diff_gyr;
        assert!(close(num(&row["delta"]), delta), "{row}");
        assert!(row["unavailable"].is_null(), "{row}");
    }
    // The Ferrers rows carry their parameters; the fitted one its residual.
    let ferrers = bar_row(&json, "ferrers");
    assert!(close(num(&ferrers["ferrers_mass_msun"]), 10f64.powf(9.15)));
    assert!(ferrers["fit_relative_rms_residual"].is_null());
    let fitted = bar_row(&json, "ferrers_fitted");
    let residual = num(&fitted["fit_relative_rms_residual"]);
    assert!(residual > 0.0 && residual < 1.0, "{residual}");
    assert_eq!(fitted["fitted_to_normalisation"], "corotation");
    assert!(ferrers["fitted_to_normalisation"].is_null());
}

#[test]
fn ferrers_scenario_takes_its_resonance_from_the_ferrers_bar_and_marks_that_row() {
    let path = scenario_path("ferrers_bar.toml");
    let json = analytic_json(&[&path]);
    let scenario = load(Some(std::path::Path::new(&path))).unwrap();
    let res = scenario.resonance().unwrap();
    // The main block is the Ferrers bar's (r_res from the full potential, not the flat curve).
    assert!(close(
        num(&json["resonance"]["epsilon_km2_s2"]),
        res.epsilon
    ));
    assert!(close(num(&json["resonance"]["radius_kpc"]), res.radius));
    assert!(num(&json["resonance"]["radius_kpc"]) > 230.0 / 35.0);
    let ferrers = bar_row(&json, "ferrers");
    assert_eq!(ferrers["scenario_bar"], true);
    assert_row_is_resonance_block(ferrers, &json["resonance"]);
    assert_eq!(bar_row(&json, "analytic_corotation")["scenario_bar"], false);
    // And the corotation row is the fiducial scenario's resonance block: only the bar differs.
    let fiducial = analytic_json(&[]);
    assert_row_is_resonance_block(
        bar_row(&json, "analytic_corotation"),
        &fiducial["resonance"],
    );
}

#[test]
fn ferrers_scenario_prints_where_epsilon_and_r_res_came_from() {
    let path = scenario_path("ferrers_bar.toml");
    let out = erasure(&["analytic", &path]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let provenance = load(Some(std::path::Path::new(&path)))
        .unwrap()
        .resonance_provenance();
    assert!(provenance.contains("ferrers") && provenance.contains("m = 2"));
    assert!(
        text.contains(&provenance),
        "provenance line missing from:\n{text}"
    );
    assert!(text.contains("The bars side by side"), "{text}");
    assert!(text.contains("* Ferrers (ferrers_* keys)"), "{text}");
}

#[test]
fn tidal_block_is_the_tidal_quadrature_beside_the_closed_form_fixed_centre_d() {
    use erasure::diffusion::tidal::{TidalQuadrature, diffusion_coefficient};
    use erasure::report::analytic::tidal_block;
    let json = analytic_json(&[]);
    let tidal = &json["tidal"];
    let scenario = erasure::scenario::load(None).unwrap();
    let (res, pop) = (scenario.resonance().unwrap(), scenario.population());
    let per_gyr = erasure::units::per_time_unit_to_per_gyr;
    let expected = per_gyr(diffusion_coefficient(
        &res,
        &pop,
        true,
        &TidalQuadrature::STANDARD,
    ));
    assert!(close(
        tidal["d_ii_kpc2_km2_s2_per_gyr"].as_f64().unwrap(),
        expected
    ));
    // The fixed-centre value is the one the cumulative table ends on (same mass range).
    let last = json["cumulative"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert!(close(
        tidal["d_ii_fixed_centre_kpc2_km2_s2_per_gyr"]
            .as_f64()
            .unwrap(),
        last["d_ii_kpc2_km2_s2_per_gyr"].as_f64().unwrap()
    ));
    // The quadrature reproduces the fixed-centre closed form: the accuracy the block reports.
    let check = tidal_block(&res, &pop).quadrature_relative_check;
    assert!(
        check < 1e-6,
        "tidal quadrature misses the fixed-centre closed form by {check:e}"
    );
    // Subtracting the centre's kick can only remove the distant (common) part: D falls.
    assert!(
        expected
            < tidal["d_ii_fixed_centre_kpc2_km2_s2_per_gyr"]
                .as_f64()
                .unwrap()
    );
}
