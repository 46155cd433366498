//! `erasure run`'s writers: the HDF5 file read back in Rust, atomic writing, the JSON keys,
//! `--per-star`.

use erasure::output::hdf5::write_run;
use erasure::output::run_json::run_json;
use erasure::report::run::{RunOutput, run_scenario, setup};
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
    let RunOutput { stars, summary, .. } = run_scenario(&s, Some(2), true, &|| {}).unwrap();
    let rows = stars.unwrap();
    let dir = tmpdir("h5");
    let path = dir.join("run.h5");
    // no child may be forked while the file is open here (`common::opening_in_process`)
    let _guard = crate::common::opening_in_process();
    write_run(&path, &summary, Some(&rows), &scenario.resolved_toml()).unwrap();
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
    let want: Vec<f64> = rows.iter().map(|r| r.x).collect();
    assert_eq!(x, want);
    let index: Vec<u64> = f.dataset("stars/index").unwrap().read_raw().unwrap();
    assert_eq!(index, (0..6).collect::<Vec<u64>>());
    // the intervals are (times, 2) and bracket the point values
    for (ci, value) in [
        ("escaped_fraction_ci68", "escaped_fraction"),
        ("untrapped_fraction_ci68", "untrapped_fraction"),
        (
            "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
            "d_ii_measured_kpc2_km2_s2_per_gyr",
        ),
    ] {
        let ds = f.dataset(&format!("time_series/{ci}")).unwrap();
        assert_eq!(ds.shape(), vec![3, 2], "{ci}");
        let lohi: Vec<f64> = ds.read_raw().unwrap();
        let v: Vec<f64> = f
            .dataset(&format!("time_series/{value}"))
            .unwrap()
            .read_raw()
            .unwrap();
        for (k, v) in v.iter().enumerate() {
            assert!(lohi[2 * k] <= *v && *v <= lohi[2 * k + 1], "{ci}[{k}]");
            assert!(lohi[2 * k + 1] > lohi[2 * k], "{ci}[{k}] is empty");
        }
    }
    let bins: Vec<f64> = f
        .dataset("mass_bins/mass_min_msun")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(bins, vec![1e8, 1e9]);
    // every dataset carries a units attribute
    for g in ["time_series", "mass_bins", "stars"] {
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
    let summary = run_scenario(&s, Some(1), false, &|| {}).unwrap().summary;
    let dir = tmpdir("bad");
    let _guard = crate::common::opening_in_process();
    let missing = dir.join("no-such-dir").join("run.h5");
    assert!(write_run(&missing, &summary, None, "").is_err());
    assert!(!missing.exists());
    // a path that is a directory: refused, nothing left behind in its parent
    let target = dir.join("is-a-dir");
    std::fs::create_dir_all(&target).unwrap();
    assert!(write_run(&target, &summary, None, "").is_err());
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
    let one = run_scenario(&s, Some(1), false, &|| {}).unwrap().summary;
    let two = run_scenario(&s, Some(2), false, &|| {}).unwrap().summary;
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
        "escaped_fraction_ci68",
        "untrapped_fraction",
        "untrapped_fraction_ci68",
        "predicted_escaped_fraction_free",
        "predicted_escaped_fraction_libration",
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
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
    // a fraction of 0/N still has a non-empty interval: [0, 1 - 0.1587^(1/N)]
    let esc = a["escaped_fraction"].as_array().unwrap();
    let ci = a["escaped_fraction_ci68"].as_array().unwrap();
    assert_eq!(esc.len(), ci.len());
    for (e, c) in esc.iter().zip(ci) {
        let (lo, hi) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        let e = e.as_f64().unwrap();
        assert!(lo <= e && e <= hi && hi > lo, "{e} in [{lo}, {hi}]");
    }
    for b in a["mass_bins"].as_array().unwrap() {
        for key in [
            "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
            "kick_sum_excess_kurtosis_stderr",
            "expected_encounters_per_star",
            "escaped_with_largest_kick_here",
        ] {
            assert!(b.get(key).is_some(), "mass_bins[].{key}");
        }
    }
    // the only difference between --threads 1 and 2 is the threads key itself
    a.as_object_mut().unwrap().remove("threads");
    b.as_object_mut().unwrap().remove("threads");
    assert_eq!(a, b);
}

fn erasure(args: &[&str]) -> std::process::Output {
    let _guard = crate::common::spawning();
    std::process::Command::new(env!("CARGO_BIN_EXE_erasure"))
        .args(args)
        .output()
        .expect("the erasure binary runs")
}

#[test]
fn per_star_without_out_is_refused_before_running() {
    let out = erasure(&["run", "--per-star", "--stars", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--per-star") && err.contains("--out"), "{err}");
}

#[test]
fn per_star_writes_the_stars_group_and_its_absence_writes_none() {
    let dir = tmpdir("perstar");
    let scenario = dir.join("small.toml");
    std::fs::write(
        &scenario,
        "seed = 4242\n[subhaloes]\nmass_min_msun = 1e8\n[ensemble]\nstars = 3\nduration_gyr = 0.1\noutput_interval_myr = 50\n",
    )
    .unwrap();
    let with = dir.join("with.h5");
    let without = dir.join("without.h5");
    let s = scenario.to_str().unwrap();
    let a = erasure(&["run", s, "--per-star", "--out", with.to_str().unwrap()]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    // the memory estimate names the per-star cost
    assert!(String::from_utf8_lossy(&a.stderr).contains("MiB"));
    let b = erasure(&["run", s, "--out", without.to_str().unwrap()]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let _guard = crate::common::opening_in_process();
    let fa = hdf5::File::open(&with).unwrap();
    let fb = hdf5::File::open(&without).unwrap();
    assert_eq!(
        fa.dataset("stars/escaped").unwrap().shape(),
        vec![3],
        "one row per star"
    );
    assert!(fb.group("stars").is_err(), "no /stars/ without --per-star");
    // and the time series do not depend on whether the stars were kept
    let ta: Vec<f64> = fa
        .dataset("time_series/d_ii_measured_kpc2_km2_s2_per_gyr")
        .unwrap()
        .read_raw()
        .unwrap();
    let tb: Vec<f64> = fb
        .dataset("time_series/d_ii_measured_kpc2_km2_s2_per_gyr")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(ta, tb);
    drop((fa, fb));
    std::fs::remove_dir_all(dir).unwrap();
}
