//! Parameter scans: `erasure scan SCENARIO --vary KEY=V1,V2,... --out FILE`.
//! Each point's group must hold exactly (bit for bit) what a plain `erasure run` with the same
//! `--set` overrides writes, whatever the thread count; the summary must carry the run's and
//! the analytic report's own numbers; a bad value anywhere must be refused before any point
//! runs; an existing output file is never replaced. Tiny scenarios (5-9 stars, 0.3 Gyr): each
//! test takes a few seconds.

use hdf5::types::VarLenUnicode;
use serde_json::Value;
use std::path::PathBuf;

use crate::common;
use common::{dataset_bits, ok, opening_in_process, refused, text_attr};

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("scan", name, SCENARIO)
}

const SCENARIO: &str = r#"
seed = 4242
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 7
duration_gyr = 0.3
output_interval_myr = 100
"#;

/// A run's contents under `group` (a run file's root or a scan's point group): the attributes
/// `seed`, `scenario`, `mode`, `kick` and every dataset of its subgroups as exact bits with
/// its units, names relative to `group`, sorted: equal lists iff equal contents.
fn run_contents(group: &hdf5::Group) -> Vec<(String, String)> {
    let mut out = vec![
        (
            "@seed".to_string(),
            group
                .attr("seed")
                .unwrap()
                .read_scalar::<u64>()
                .unwrap()
                .to_string(),
        ),
        ("@scenario".into(), text_attr(group, "scenario")),
        ("@mode".into(), text_attr(group, "mode")),
        ("@kick".into(), text_attr(group, "kick")),
    ];
    for sub in group.groups().unwrap() {
        let prefix = sub.name().rsplit('/').next().unwrap().to_string();
        for ds in sub.datasets().unwrap() {
            let name = ds.name().rsplit('/').next().unwrap().to_string();
            out.push((format!("{prefix}/{name}"), dataset_bits(&ds)));
        }
    }
    out.sort();
    out
}

/// The last element of a JSON array of numbers.
fn last(v: &Value) -> &Value {
    v.as_array().unwrap().last().unwrap()
}

#[test]
fn every_point_of_a_two_by_two_scan_is_the_plain_run_with_its_overrides() {
    let dir = tmpdir("equal");
    let axes = [
        ("subhaloes.wdm_mass_kev", ["3", "30"]),
        ("ensemble.stars", ["5", "9"]),
    ];
    let json = ok(
        &dir,
        &[
            "scan",
            "s.toml",
            "--vary",
            "subhaloes.wdm_mass_kev=3,30",
            "--vary",
            "ensemble.stars=5,9",
            "--threads",
            "2",
            "--json",
            "--out",
            "scan.h5",
        ],
    );
    let scan: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(scan["provenance"]["seed"], 4242);
    assert!(
        scan["provenance"]["scenario_toml"]
            .as_str()
            .unwrap()
            .contains("stars = 7"),
        "the provenance's scenario is the base scenario"
    );
    let points = scan["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    assert_eq!(scan["point_count"], 4);

    // Row-major, the last axis fastest; each point against its plain run (on 1 thread: the
    // bits must not depend on the thread count) and its analytic report.
    let mut plain = Vec::new();
    for (i, point) in points.iter().enumerate() {
        let (a, b) = (axes[0].1[i / 2], axes[1].1[i % 2]);
        assert_eq!(point["index"], i);
        let keys: Vec<&str> = point["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v["key"].as_str().unwrap())
            .collect();
        assert_eq!(keys, [axes[0].0, axes[1].0]);
        assert_eq!(point["values"][0]["value"].to_string(), a);
        assert_eq!(point["values"][1]["value"].to_string(), b);
        assert_eq!(point["stars"].to_string(), b);

        let set_a = format!("{}={a}", axes[0].0);
        let set_b = format!("{}={b}", axes[1].0);
        let out = format!("run{i}.h5");
        let run: Value = serde_json::from_str(&ok(
            &dir,
            &[
                "run",
                "s.toml",
                "--set",
                &set_a,
                "--set",
                &set_b,
                "--threads",
                "1",
                "--json",
                "--out",
                &out,
            ],
        ))
        .unwrap();
        let analytic: Value = serde_json::from_str(&ok(
            &dir,
            &[
                "analytic", "s.toml", "--set", &set_a, "--set", &set_b, "--json",
            ],
        ))
        .unwrap();
        // Exact equality: the summary copies the reports' numbers, it computes none.
        assert_eq!(
            point["d_ii_analytic_kpc2_km2_s2_per_gyr"],
            run["d_ii_analytic_kpc2_km2_s2_per_gyr"]
        );
        assert_eq!(point["t_diff_gyr"], run["t_diff_gyr"]);
        assert_eq!(point["erasure_mass_msun"], analytic["erasure_mass_msun"]);
        assert_eq!(point["last_time_gyr"], *last(&run["times_gyr"]));
        assert_eq!(point["escaped_fraction"], *last(&run["escaped_fraction"]));
        assert_eq!(
            point["escaped_fraction_ci68"],
            *last(&run["escaped_fraction_ci68"])
        );
        assert_eq!(
            point["d_ii_measured_kpc2_km2_s2_per_gyr"],
            *last(&run["d_ii_measured_kpc2_km2_s2_per_gyr"])
        );
        assert_eq!(
            point["d_ii_measured_ci68_kpc2_km2_s2_per_gyr"],
            *last(&run["d_ii_measured_ci68_kpc2_km2_s2_per_gyr"])
        );
        plain.push(out);
    }
    // A control: the two WDM masses give different D_II, so the comparisons above can fail.
    assert_ne!(
        points[0]["d_ii_analytic_kpc2_km2_s2_per_gyr"],
        points[2]["d_ii_analytic_kpc2_km2_s2_per_gyr"]
    );

    let _guard = opening_in_process();
    let file = hdf5::File::open(dir.join("scan.h5")).unwrap();
    assert_eq!(
        file.attr("points").unwrap().read_scalar::<u64>().unwrap(),
        4
    );
    let vary: Value = serde_json::from_str(&text_attr(&file, "vary")).unwrap();
    assert_eq!(vary, scan["vary"]);
    let keys: Vec<String> = file
        .attr("vary_keys")
        .unwrap()
        .read_raw::<VarLenUnicode>()
        .unwrap()
        .iter()
        .map(ToString::to_string)
        .collect();
    assert_eq!(keys, [axes[0].0, axes[1].0]);
    for name in ["command", "version", "git_commit"] {
        assert!(!text_attr(&file, name).is_empty(), "root attribute {name}");
    }
    assert_eq!(
        text_attr(&file, "scenario"),
        scan["provenance"]["scenario_toml"].as_str().unwrap()
    );
    let mut seen = Vec::new();
    for (i, out) in plain.iter().enumerate() {
        let group = file.group(&format!("point_00{i}")).unwrap();
        let run = hdf5::File::open(dir.join(out)).unwrap();
        let (ours, theirs) = (run_contents(&group), run_contents(&run));
        assert!(ours.len() > 20, "{} entries only", ours.len());
        assert_eq!(ours, theirs, "point {i} against {out}");
        assert_eq!(
            text_attr(&group, "overrides"),
            format!(
                "{} = {}\n{} = {}\n",
                axes[0].0,
                axes[0].1[i / 2],
                axes[1].0,
                axes[1].1[i % 2]
            )
        );
        seen.push(ours);
    }
    assert_ne!(seen[0], seen[1], "different points differ");
    let summary = file.group("summary").unwrap();
    let escaped: Vec<f64> = summary
        .dataset("escaped_fraction")
        .unwrap()
        .read_raw()
        .unwrap();
    let from_json: Vec<f64> = points
        .iter()
        .map(|p| p["escaped_fraction"].as_f64().unwrap())
        .collect();
    assert_eq!(escaped, from_json);
}

#[test]
fn a_bad_value_anywhere_is_refused_before_any_point_runs() {
    let dir = tmpdir("bad");
    let err = refused(
        &dir,
        &[
            "scan",
            "s.toml",
            "--vary",
            "subhaloes.wdm_mass_kev=3,30",
            "--vary",
            "ensemble.stars=5,9,-4",
            "--out",
            "scan.h5",
        ],
    );
    // The last value of the fastest axis: point 3 of 6, before point 1 ran.
    assert!(err.contains("scan point 3 of 6"), "{err}");
    assert!(
        err.contains("ensemble.stars") && err.contains("-4"),
        "{err}"
    );
    assert!(!err.contains("done in"), "a point ran: {err}");
    assert!(!dir.join("scan.h5").exists());

    for (args, says) in [
        (
            vec!["--vary", "seed=1,2", "--vary", "seed=3"],
            "varied twice",
        ),
        (vec!["--vary", "ensemble.seed=1,2"], "ensemble.seed"),
        (vec!["--vary", "seed="], "empty"),
        (vec!["--vary", "seed=1,,2"], "empty"),
        (
            vec!["--vary", "seed=1,2", "--set", "seed=5"],
            "set it or vary it",
        ),
        (vec!["--vary", "seed=[1,2"], "not closed"),
    ] {
        let mut all = vec!["scan", "s.toml", "--out", "scan.h5"];
        all.extend(args.iter());
        let err = refused(&dir, &all);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!dir.join("scan.h5").exists());
    }

    // A mistyped product is refused unless confirmed.
    let many: Vec<String> = (0..101).map(|s| s.to_string()).collect();
    let vary = format!("seed={}", many.join(","));
    let err = refused(
        &dir,
        &["scan", "s.toml", "--vary", &vary, "--out", "scan.h5"],
    );
    assert!(err.contains("101 points") && err.contains("--yes"), "{err}");
}

#[test]
fn an_existing_output_file_is_never_replaced() {
    let dir = tmpdir("exists");
    std::fs::write(dir.join("old.h5"), "precious").unwrap();
    let err = refused(
        &dir,
        &["scan", "s.toml", "--vary", "seed=1,2", "--out", "old.h5"],
    );
    assert!(err.contains("old.h5") && err.contains("exists"), "{err}");
    assert!(!err.contains("done in"), "a point ran: {err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("old.h5")).unwrap(),
        "precious"
    );
}
