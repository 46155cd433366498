//! `erasure run`'s writers: the HDF5 file read back in Rust, atomic writing, the JSON keys.

use erasure::output::hdf5::write_run;
use erasure::output::run_json::run_json;
use erasure::report::run::{run_scenario, setup};
use hdf5::types::VarLenUnicode;

fn small_scenario() -> erasure::scenario::Scenario {
    let text = r#"
seed = 4242
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 6
duration_gyr = 0.3
output_interval_myr = 100
"#;
    erasure::scenario::parse(text, "<test>").expect("valid scenario")
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("erasure-h3-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn hdf5_file_reads_back_with_units_and_provenance() {
    let scenario = small_scenario();
    let s = setup(&scenario).unwrap();
    let (records, summary) = run_scenario(&s, Some(2), &|| {}).unwrap();
    let dir = tmpdir("h5");
    let path = dir.join("run.h5");
    write_run(&path, &summary, &records, &scenario.resolved_toml()).unwrap();
    let f = hdf5::File::open(&path).unwrap();
    assert_eq!(f.attr("seed").unwrap().read_scalar::<u64>().unwrap(), 4242);
    let toml: VarLenUnicode = f.attr("scenario").unwrap().read_scalar().unwrap();
    // the stored scenario parses back to the same scenario
    let again = erasure::scenario::parse(toml.as_str(), "<stored>").unwrap();
    assert_eq!(again.resolved, scenario.resolved);
    for name in ["version", "git_commit"] {
        let v: VarLenUnicode = f.attr(name).unwrap().read_scalar().unwrap();
        assert!(!v.as_str().is_empty());
    }
    let times: Vec<f64> = f
        .dataset("time_series/times_gyr")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(times.len(), 3);
    assert!((times[2] - 0.3).abs() < 1e-12);
    let x: Vec<f64> = f.dataset("stars/x_kpc_km_s").unwrap().read_raw().unwrap();
    let want: Vec<f64> = records.iter().map(|r| r.last.x).collect();
    assert_eq!(x, want);
    // every dataset carries a units attribute
    for g in ["time_series", "stars"] {
        let group = f.group(g).unwrap();
        for name in group.member_names().unwrap() {
            let ds = group.dataset(&name).unwrap();
            let u: VarLenUnicode = ds.attr("units").unwrap().read_scalar().unwrap();
            assert!(!u.as_str().is_empty(), "{g}/{name}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_bad_path_leaves_no_file() {
    let scenario = small_scenario();
    let s = setup(&scenario).unwrap();
    let (records, summary) = run_scenario(&s, Some(1), &|| {}).unwrap();
    let dir = tmpdir("bad");
    let missing = dir.join("no-such-dir").join("run.h5");
    assert!(write_run(&missing, &summary, &records, "").is_err());
    assert!(!missing.exists());
    // a path that is a directory: refused, nothing left behind in its parent
    let target = dir.join("is-a-dir");
    std::fs::create_dir_all(&target).unwrap();
    assert!(write_run(&target, &summary, &records, "").is_err());
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn json_has_the_issue_keys_and_threads_change_no_number() {
    let scenario = small_scenario();
    let s = setup(&scenario).unwrap();
    let (_, one) = run_scenario(&s, Some(1), &|| {}).unwrap();
    let (_, two) = run_scenario(&s, Some(2), &|| {}).unwrap();
    let mut a = run_json(&one, 1, scenario.resolved_json());
    let mut b = run_json(&two, 2, scenario.resolved_json());
    for key in [
        "seed",
        "stars",
        "threads",
        "mode",
        "encounters",
        "times_gyr",
        "delta_i_rms_kpc_km_s",
        "escaped_fraction",
        "escaped_fraction_stderr",
        "untrapped_fraction",
        "predicted_escaped_fraction_free",
        "predicted_escaped_fraction_libration",
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        "d_ii_analytic_kpc2_km2_s2_per_gyr",
        "t_diff_gyr",
        "single_kick_escape_share",
        "largest_kick",
    ] {
        assert!(a.get(key).is_some(), "missing {key}");
    }
    for key in [
        "mass_msun",
        "impact_parameter_kpc",
        "speed_km_s",
        "delta_i_kpc_km_s",
    ] {
        assert!(a["largest_kick"].get(key).is_some(), "largest_kick.{key}");
    }
    // the only difference between --threads 1 and 2 is the threads key itself
    a.as_object_mut().unwrap().remove("threads");
    b.as_object_mut().unwrap().remove("threads");
    assert_eq!(a, b);
}
