//! MPI ensembles, only with `--features mpi` (`cargo test --workspace --features
//! erasure-cli/mpi --test mpi`; needs Open MPI's `mpirun`, installed by
//! `.ci/install-deps --mpi`): `mpirun -n K
//! erasure run` must give, for K = 1, 2, 3, the bits of the one-process run: every HDF5
//! dataset and attribute (provenance's `command` aside, which is the same argv here
//! anyway), the JSON, the table, and with `--per-star` the `/stars/` group; the ranks > 0 print
//! nothing (stdout is exactly one run's). K = 3 over 2 stars leaves rank 0 with no star. A bad
//! scenario fails on every rank and is said once, with no rank left waiting; ranks given
//! different runs are refused. `mpirun -n K erasure scan` must give, for K =
//! 1, 2, 3 over 4 points and K = 3 over 2 points (rank 2 idle), the one-process scan's bits:
//! every point's group, the summary table, the root attributes, the JSON and the table; a point
//! that fails on rank 1 is said once by rank 0, naming the rank and the point, with a non-zero
//! exit and no file. Tiny scenarios (2 to 7 stars, 0.3 Gyr): about a minute in all.
#![cfg(feature = "mpi")]

mod common;

use common::{contents, json_without_command, spawning};
use std::path::{Path, PathBuf};
use std::process::Output;

const SCENARIO: &str = r#"
seed = 4242
[subhaloes]
mass_min_msun = 1e8
[ensemble]
stars = 7
duration_gyr = 0.3
output_interval_myr = 100
"#;

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("mpi", name, SCENARIO)
}

/// `erasure ARGS` in `dir`, under `mpirun -n K` if `ranks` is given (as root it needs
/// --allow-run-as-root; more ranks than the 2 cores, --oversubscribe), with a time limit so
/// that a hang fails the test rather than the CI job.
fn erasure(dir: &Path, ranks: Option<usize>, args: &[&str]) -> Output {
    let _guard = spawning();
    let bin = env!("CARGO_BIN_EXE_erasure");
    let mut command = std::process::Command::new("timeout");
    command.current_dir(dir).arg("120");
    if let Some(k) = ranks {
        command.args([
            "mpirun",
            "--allow-run-as-root",
            "--oversubscribe",
            "-n",
            &k.to_string(),
        ]);
    }
    let out = command
        .arg(bin)
        .args(args)
        .output()
        .expect("timeout, mpirun and erasure run");
    assert_ne!(
        out.status.code(),
        Some(124),
        "erasure {args:?} under {ranks:?} ranks did not end within 120 s"
    );
    out
}

fn ok(dir: &Path, ranks: Option<usize>, args: &[&str]) -> (String, String) {
    let out = erasure(dir, ranks, args);
    assert!(
        out.status.success(),
        "erasure {args:?} under {ranks:?} ranks failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The table without its last line (`written: FILE`, which names the file).
fn table_without_written(text: &str) -> &str {
    let cut = text
        .trim_end()
        .rfind('\n')
        .expect("a table of several lines");
    assert!(text[cut..].contains("written: "), "{text}");
    &text[..cut]
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// `erasure ARGS --out FILE` (table) and `erasure ARGS --json --out FILE` under each of
/// `ranks`, against one process: JSON, table and both files bit for bit, nothing printed twice,
/// the ranks named on stderr once; and a control, `ARGS CONTROL` under 2 ranks, whose file
/// must differ. The one process's file contents and, per rank count, the stderr of its table
/// run, for the caller's own checks.
fn same_as_one_process(
    dir: &Path,
    args: &[&str],
    control: &[&str],
    ranks: &[usize],
) -> (Vec<(String, String)>, Vec<String>) {
    let with = |extra: &[&str], out: &str, json: bool| {
        let mut a = args.to_vec();
        a.extend_from_slice(extra);
        if json {
            a.push("--json");
        }
        a.extend_from_slice(&["--out", out]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let (one_table, _) = ok(dir, None, &strs(&with(&[], "one.h5", false)));
    let (one_json, _) = ok(dir, None, &strs(&with(&[], "one-json.h5", true)));
    let one = contents(&dir.join("one.h5"));
    assert!(one.len() > 20, "the comparison sees the datasets: {one:?}");
    assert_eq!(contents(&dir.join("one-json.h5")), one);

    // Control: the comparison can fail.
    ok(dir, Some(2), &strs(&with(control, "control.h5", false)));
    assert_ne!(contents(&dir.join("control.h5")), one, "{control:?}");

    let mut stderrs = Vec::new();
    for &k in ranks {
        let out = format!("k{k}.h5");
        let (table, stderr) = ok(dir, Some(k), &strs(&with(&[], &out, false)));
        assert_eq!(
            table_without_written(&table),
            table_without_written(&one_table),
            "{k} ranks: the table"
        );
        assert_eq!(contents(&dir.join(&out)), one, "{k} ranks: {out}");
        let out = format!("k{k}-json.h5");
        let (json, _) = ok(dir, Some(k), &strs(&with(&[], &out, true)));
        // The whole stdout is one JSON object: the ranks > 0 printed nothing.
        assert_eq!(
            json_without_command(&json),
            json_without_command(&one_json),
            "{k} ranks: the JSON"
        );
        assert_eq!(contents(&dir.join(&out)), one, "{k} ranks: {out}");
        let notices = stderr.matches("erasure: MPI: ").count();
        if k > 1 {
            assert_eq!(notices, 1, "{k} ranks: rank 0 alone says so: {stderr}");
            assert!(stderr.contains(&format!("MPI: {k} ranks")), "{stderr}");
        } else {
            assert_eq!(notices, 0, "one rank is the one-process run: {stderr}");
        }
        stderrs.push(stderr);
    }
    (one, stderrs)
}

/// `erasure run s.toml --threads 1 EXTRA` under `ranks` against one process
/// ([`same_as_one_process`]; the control: another seed).
fn run_same_as_one_process(dir: &Path, extra: &[&str], ranks: &[usize]) {
    let mut args = vec!["run", "s.toml", "--threads", "1"];
    args.extend_from_slice(extra);
    let (one, _) = same_as_one_process(dir, &args, &["--seed", "7"], ranks);
    if extra.contains(&"--per-star") {
        assert!(
            one.iter().any(|(name, _)| name == "/stars/x_kpc_km_s"),
            "the per-star rows are compared: {one:?}"
        );
    }
}

#[test]
fn one_two_and_three_ranks_equal_one_process_bit_for_bit() {
    let dir = tmpdir("equal");
    run_same_as_one_process(&dir, &[], &[1, 2, 3]);
}

#[test]
fn per_star_rows_over_ranks_equal_one_process_bit_for_bit() {
    let dir = tmpdir("per-star");
    run_same_as_one_process(&dir, &["--per-star"], &[2, 3]);
}

#[test]
fn more_ranks_than_stars_leaves_a_rank_empty_and_changes_no_bit() {
    // 3 ranks over 2 stars: rank 0 runs [0, 0), rank 1 [0, 1), rank 2 [1, 2).
    let dir = tmpdir("empty");
    run_same_as_one_process(&dir, &["--stars", "2", "--per-star"], &[3]);
}

#[test]
fn a_bad_scenario_fails_on_every_rank_and_is_said_once() {
    let dir = tmpdir("bad");
    let out = erasure(
        &dir,
        Some(3),
        &["run", "s.toml", "--set", "ensemble.stars=0"],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.matches("erasure: error:").count(),
        1,
        "the error once: {stderr}"
    );
    assert!(stderr.contains("ensemble.stars"), "names the key: {stderr}");
    assert!(
        stderr.contains("MPI: 3 of 3 ranks failed before the run"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty(), "no results: {:?}", out.stdout);

    // A part is one process: refused under 2 ranks, no file written.
    let out = erasure(
        &dir,
        Some(2),
        &["run", "s.toml", "--star-range", "0..3", "--partial", "p.h5"],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("erasure: error:").count(), 1, "{stderr}");
    assert!(stderr.contains("--star-range/--partial"), "{stderr}");
    assert!(!dir.join("p.h5").exists());

    // So is a checkpointed run (its state is every star's, saved into one file).
    let out = erasure(
        &dir,
        Some(2),
        &[
            "run",
            "s.toml",
            "--checkpoint",
            "ck.h5",
            "--checkpoint-every-gyr",
            "0.1",
        ],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("erasure: error:").count(), 1, "{stderr}");
    assert!(stderr.contains("--checkpoint"), "{stderr}");
    assert!(!dir.join("ck.h5").exists());
}

#[test]
fn a_failure_on_one_rank_or_different_runs_end_every_rank() {
    let dir = tmpdir("one-fails");
    let bin = env!("CARGO_BIN_EXE_erasure");
    // MPMD: rank 0 runs s.toml, ranks 1 and 2 a scenario that does not exist. Rank 0 must not
    // wait for them; the error of rank 1 (the lowest failed) is said once.
    let out = erasure(
        &dir,
        Some(1),
        &["run", "s.toml", ":", "-n", "2", bin, "run", "nosuch.toml"],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("erasure: error:").count(), 1, "{stderr}");
    assert!(
        stderr.contains("2 of 3 ranks failed before the run; the error of rank 1")
            && stderr.contains("nosuch.toml"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());

    // Ranks given different seeds would merge into no run: refused, once.
    let out = erasure(
        &dir,
        Some(1),
        &[
            "run", "s.toml", ":", "-n", "1", bin, "run", "s.toml", "--seed", "3",
        ],
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("erasure: error:").count(), 1, "{stderr}");
    assert!(stderr.contains("were given different runs"), "{stderr}");
    assert!(out.stdout.is_empty());
}

/// `erasure scan s.toml --threads 1 --vary VARY...` of `points` points under `ranks` against
/// one process ([`same_as_one_process`]: every point's group, the summary table and the root
/// attributes bit for bit; the control: a higher mass_min_msun, which changes every point);
/// rank 0 reports its own points, the other ranks none.
fn scan_same_as_one_process(dir: &Path, vary: &[&str], points: usize, ranks: &[usize]) {
    let mut args = vec!["scan", "s.toml", "--threads", "1"];
    for v in vary {
        args.extend(["--vary", v]);
    }
    let control = ["--set", "subhaloes.mass_min_msun=2e8"];
    let (one, stderrs) = same_as_one_process(dir, &args, &control, ranks);
    for i in 0..points {
        let group = format!("/point_{i:03}/time_series/");
        assert!(
            one.iter()
                .filter(|(name, _)| name.starts_with(&group))
                .count()
                > 10,
            "{group} is compared: {one:?}"
        );
    }
    assert!(
        !one.iter()
            .any(|(name, _)| name.starts_with(&format!("/point_{points:03}"))),
        "{points} points only: {one:?}"
    );
    assert!(
        one.iter()
            .any(|(name, _)| name == "/summary/escaped_fraction"),
        "{one:?}"
    );
    for (k, stderr) in ranks.iter().zip(&stderrs) {
        assert_eq!(
            stderr.matches("done in").count(),
            points.div_ceil(*k),
            "{k} ranks: {stderr}"
        );
        if *k > 1 {
            assert!(
                stderr.contains(&format!("{points} points dealt round-robin")),
                "{stderr}"
            );
        }
    }
}

#[test]
fn a_scan_over_one_two_and_three_ranks_equals_one_process_bit_for_bit() {
    // 4 points: under 3 ranks, rank 0 runs points 0 and 3, ranks 1 and 2 one each.
    let dir = tmpdir("scan");
    scan_same_as_one_process(
        &dir,
        &["subhaloes.wdm_mass_kev=3,30", "ensemble.stars=2,4"],
        4,
        &[1, 2, 3],
    );
}

#[test]
fn a_scan_of_fewer_points_than_ranks_leaves_a_rank_idle_and_changes_no_bit() {
    // 3 ranks over 2 points: rank 2 runs none and sends an empty share.
    let dir = tmpdir("scan-idle");
    scan_same_as_one_process(&dir, &["seed=1,2"], 2, &[3]);
}

#[test]
fn a_scan_point_failing_on_another_rank_is_said_by_rank_0_with_a_non_zero_exit() {
    let dir = tmpdir("scan-fails");
    // An OLR scan whose second point (r_core = 10 kpc) has no co-rotation radius at 35
    // km/s/kpc: its run sets up (the OLR exists), but its analytic report (which places
    // co-rotation too) fails as the point runs.
    let scan = |vary: &str, out: &str| {
        vec![
            "scan".to_string(),
            "s.toml".into(),
            "--set".into(),
            "resonance.n_r=1".into(),
            "--vary".into(),
            vary.into(),
            "--threads".into(),
            "1".into(),
            "--out".into(),
            out.into(),
        ]
    };
    let says = "scan point 2 of ";
    let why = "(index 1: galaxy.core_radius_kpc = 10): analytic model";
    // In one process: the point's own failure.
    let out = erasure(
        &dir,
        None,
        &strs(&scan("galaxy.core_radius_kpc=0.1,10", "one.h5")),
    );
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(says) && stderr.contains(why), "{stderr}");
    assert!(!dir.join("one.h5").exists());
    // The control: the first point alone runs.
    ok(
        &dir,
        Some(2),
        &strs(&scan("galaxy.core_radius_kpc=0.1,0.2", "good.h5")),
    );
    assert!(dir.join("good.h5").exists());

    // Point 1 on rank 1 of 2; on rank 1 of 3, with rank 2's good point received after it.
    for (k, values) in [(2, "0.1,10"), (3, "0.1,10,0.2")] {
        let out_file = format!("k{k}.h5");
        let vary = format!("galaxy.core_radius_kpc={values}");
        let out = erasure(&dir, Some(k), &strs(&scan(&vary, &out_file)));
        assert!(!out.status.success(), "{k} ranks: a non-zero exit");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            stderr.matches("erasure: error:").count(),
            1,
            "{k} ranks: the error once: {stderr}"
        );
        assert!(
            stderr.contains(&format!("MPI rank 1 of {k}"))
                && stderr.contains(says)
                && stderr.contains(why)
                && stderr.contains("does not exist"),
            "{k} ranks: rank 0 names the rank, the point and the cause: {stderr}"
        );
        assert!(out.stdout.is_empty(), "no results: {:?}", out.stdout);
        assert!(!dir.join(&out_file).exists(), "{k} ranks: no file");
    }
}
