//! `[subhaloes] response_table`: a table written by `erasure kick-response --out` (or by its
//! `--json`) calibrates the kicks of a scenario of the same host, reaches the outputs that use
//! it, and is refused for another host. The choice of the shipped table and the refusals'
//! wording are tested in process (`tests/physics/response_tables.rs`).

use crate::common::{ok, opening_in_process, refused, text_attr, tmpdir};
use erasure::diffusion::calibrated::calibrated_diffusion_coefficient;
use erasure::subhalo::KickFrame;
use erasure::subhalo::response::ResponseTable;
use serde_json::Value;
use std::path::Path;

/// A tiny kick-response grid (one mass, two impact parameters, one speed, four flybys in each
/// frame: 0.14 s of wall time for the fiducial scenario), with `extra` overrides.
fn tiny_table(dir: &Path, extra: &[&str], out: &[&str]) -> String {
    let mut args = vec![
        "kick-response",
        "--set",
        "kick_response.masses=1",
        "--set",
        "kick_response.impact_parameters=2",
        "--set",
        "kick_response.speeds=1",
        "--set",
        "kick_response.samples=4",
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(out);
    ok(dir, &args)
}

/// The fixed-centre D_II(<mass_max) of `erasure analytic --json ARGS` run in `dir`, and the JSON.
fn analytic(dir: &Path, args: &[&str]) -> (f64, Value) {
    let mut all = vec!["analytic", "--json"];
    all.extend_from_slice(args);
    let json: Value = serde_json::from_str(&ok(dir, &all)).unwrap();
    let d = json["cumulative"].as_array().unwrap().last().unwrap()["d_ii_kpc2_km2_s2_per_gyr"]
        .as_f64()
        .unwrap();
    (d, json)
}

/// The table of a `kick-response --out` file read from its datasets, with its seed and commit.
fn read_table(path: &Path) -> (ResponseTable, u64, String) {
    let _guard = opening_in_process();
    let f = hdf5::File::open(path).unwrap();
    let data = |name: &str| -> Vec<f64> { f.dataset(name).unwrap().read_raw().unwrap() };
    let table = ResponseTable {
        masses_msun: data("mass_msun"),
        impact_parameters_kpc: data("impact_parameter_kpc"),
        speeds_km_s: data("speed_km_s"),
        response_inertial: data("table/response_inertial"),
        response_inertial_error: data("table/response_inertial_error"),
        response_galactic_centre: data("table/response_galactic_centre"),
        response_galactic_centre_error: data("table/response_galactic_centre_error"),
        response_galactic_centre_per_fixed_impulse: data(
            "table/response_galactic_centre_per_fixed_impulse",
        ),
        response_galactic_centre_per_fixed_impulse_error: data(
            "table/response_galactic_centre_per_fixed_impulse_error",
        ),
        low_speed_exponent: f
            .dataset("table/low_speed_exponent")
            .unwrap()
            .read_scalar()
            .unwrap(),
    };
    let seed = f.attr("seed").unwrap().read_scalar::<u64>().unwrap();
    (table, seed, text_attr(&f, "git_commit"))
}

fn same_file(a: &str, b: &Path) -> bool {
    std::fs::canonicalize(a).unwrap() == std::fs::canonicalize(b).unwrap()
}

#[test]
fn a_measured_table_calibrates_the_d_ii_of_its_host() {
    let dir = tmpdir("tables", "measured", "");
    tiny_table(&dir, &[], &["--out", "t.h5"]);
    std::fs::write(dir.join("t.json"), tiny_table(&dir, &[], &["--json"])).unwrap();
    let calibrated = ["--set", "subhaloes.response=calibrated"];
    let (d, json) = analytic(
        &dir,
        &[&calibrated[..], &["--set", "subhaloes.response_table=t.h5"]].concat(),
    );
    // the D_II of the file's table, computed here from its datasets
    let (table, seed, commit) = read_table(&dir.join("t.h5"));
    let s = erasure::scenario::load(None).unwrap();
    let want = erasure::units::per_time_unit_to_per_gyr(calibrated_diffusion_coefficient(
        &s.resonance().unwrap(),
        &s.population(),
        &table,
        KickFrame::FixedCentre,
    ));
    assert!((d / want - 1.0).abs() < 1e-12, "{d} vs {want}");
    // the shipped table gives another D_II: the table is what changed
    let (shipped, shipped_json) = analytic(&dir, &calibrated);
    assert!((d / shipped - 1.0).abs() > 0.05, "{d} vs shipped {shipped}");
    assert_eq!(shipped_json["response_table"]["kind"], "shipped");
    // the report names the file, with the commit and seed it was measured with
    let source = &json["response_table"];
    assert_eq!(source["kind"], "file");
    assert!(same_file(
        source["path"].as_str().unwrap(),
        &dir.join("t.h5")
    ));
    assert_eq!(source["seed"].as_u64(), Some(seed));
    assert_eq!(source["git_commit"].as_str(), Some(commit.as_str()));
    let note = json["description"].as_array().unwrap();
    assert!(
        note.iter().any(|l| l
            .as_str()
            .unwrap()
            .contains("the table file (subhaloes.response_table)")),
        "{note:?}"
    );
    // its --json output holds the same table: the same D_II, bit for bit
    let (from_json, _) = analytic(
        &dir,
        &[
            &calibrated[..],
            &["--set", "subhaloes.response_table=t.json"],
        ]
        .concat(),
    );
    assert_eq!(from_json.to_bits(), d.to_bits());
    // written in a scenario file, the path is the file's directory's: run from its parent
    std::fs::write(
        dir.join("s.toml"),
        "[subhaloes]\nresponse = \"calibrated\"\nresponse_table = \"t.h5\"\n",
    )
    .unwrap();
    let parent = dir.parent().unwrap();
    let scenario = dir.join("s.toml");
    let scenario = scenario.to_str().unwrap();
    let (from_file, json) = analytic(parent, &[scenario]);
    assert_eq!(from_file.to_bits(), d.to_bits());
    let recorded = json["scenario"]["subhaloes"]["response_table"]
        .as_str()
        .unwrap();
    assert!(same_file(recorded, &dir.join("t.h5")));
    // and a run reports it in its table and its JSON
    let run = [
        "run",
        scenario,
        "--stars",
        "2",
        "--set",
        "ensemble.duration_gyr=0.05",
    ];
    let text = ok(parent, &run);
    assert!(
        text.contains("response table: the table file (subhaloes.response_table) "),
        "{text}"
    );
    let json: Value = serde_json::from_str(&ok(parent, &[&run[..], &["--json"]].concat())).unwrap();
    assert!(same_file(
        json["response_table"]["path"].as_str().unwrap(),
        &dir.join("t.h5")
    ));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_table_of_another_host_or_no_readable_table_is_refused() {
    let dir = tmpdir("tables", "refused", "");
    tiny_table(
        &dir,
        &["--set", "bar.strength=0.03"],
        &["--out", "strong.h5"],
    );
    let with = |table: &str| {
        refused(
            &dir,
            &[
                "analytic",
                "--set",
                "subhaloes.response=calibrated",
                "--set",
                &format!("subhaloes.response_table={table}"),
            ],
        )
    };
    let e = with("strong.h5");
    assert!(
        e.contains("key `subhaloes.response_table`")
            && e.contains(
                "strong.h5 was measured with bar.strength = 0.03 in the table, 0.02 here"
            )
            && e.contains("erasure kick-response SCENARIO --out T.h5"),
        "{e}"
    );
    // the same table serves its own host
    let (d, _) = analytic(
        &dir,
        &[
            "--set",
            "bar.strength=0.03",
            "--set",
            "subhaloes.response=calibrated",
            "--set",
            "subhaloes.response_table=strong.h5",
        ],
    );
    assert!(d.is_finite() && d > 0.0);
    let e = with("missing.h5");
    assert!(
        e.contains("key `subhaloes.response_table`") && e.contains("missing.h5: no such file"),
        "{e}"
    );
    let e = refused(
        &dir,
        &["analytic", "--set", "subhaloes.response_table=strong.h5"],
    );
    assert!(
        e.contains("key `subhaloes.response_table`")
            && e.contains("only with subhaloes.response = \"calibrated\""),
        "{e}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// What a refusal suggests works: a calibrated scenario of a host with no shipped table (the
/// printed bar) whose `response_table` names a file not measured yet is refused; `erasure
/// kick-response` on that same scenario and `--set` keys (it sets the response aside) writes the
/// file, and the scenario then runs with it.
#[test]
fn the_measurement_a_refusal_suggests_makes_the_scenario_run() {
    let dir = tmpdir(
        "tables",
        "suggested",
        "[bar]\nnormalisation = \"as_printed\"\n[subhaloes]\nresponse = \"calibrated\"\n",
    );
    let e = refused(&dir, &["analytic", "s.toml"]);
    assert!(
        e.contains("key `subhaloes.response`")
            && e.contains("bar.normalisation = \"corotation\" in the table, \"as_printed\" here")
            && e.contains("erasure kick-response SCENARIO --out T.h5"),
        "{e}"
    );
    std::fs::write(
        dir.join("s.toml"),
        "[bar]\nnormalisation = \"as_printed\"\n[subhaloes]\nresponse = \"calibrated\"\n\
         response_table = \"T.h5\"\n",
    )
    .unwrap();
    let e = refused(&dir, &["analytic", "s.toml"]);
    assert!(e.contains("T.h5: no such file"), "{e}");
    let set = ["--set", "subhaloes.response=calibrated"];
    tiny_table(&dir, &[&["s.toml"][..], &set].concat(), &["--out", "T.h5"]);
    let (d, json) = analytic(&dir, &["s.toml"]);
    assert!(d.is_finite() && d > 0.0);
    assert_eq!(json["response_table"]["kind"], "file");
    // the measured host is the printed bar's, recorded without the response keys
    let recorded = {
        let _guard = opening_in_process();
        text_attr(&hdf5::File::open(dir.join("T.h5")).unwrap(), "scenario")
    };
    assert!(
        recorded.contains("normalisation = \"as_printed\""),
        "{recorded}"
    );
    assert!(!recorded.contains("response_table"), "{recorded}");
    std::fs::remove_dir_all(dir).unwrap();
}
