//! MPI ensembles (issue 12 item 1), only with `--features mpi` (`cargo test --features mpi
//! --test mpi`; needs Open MPI's `mpirun`, installed by `.ci/install-deps`): `mpirun -n K
//! erasure run` must give, for K = 1, 2, 3, the bits of the one-process run: every HDF5
//! dataset and root attribute (provenance's `command` aside, which is the same argv here
//! anyway), the JSON, the table, and with `--per-star` the `/stars/` group; the ranks > 0 print
//! nothing (stdout is exactly one run's). K = 3 over 2 stars leaves rank 0 with no star. A bad
//! scenario fails on every rank and is said once, with no rank left waiting; ranks given
//! different runs are refused. Tiny scenarios (7 and 2 stars): a few seconds in all.
#![cfg(feature = "mpi")]

use hdf5::types::{IntSize, TypeDescriptor, VarLenUnicode};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// As in tests/job_arrays.rs: HDF5 opens files without close-on-exec and flocks them, so a child
/// (`mpirun` and its ranks) spawned while this process holds a file open would inherit the
/// lock. Spawning (shared) and opening a file here (exclusive) never overlap.
static FORK_GUARD: RwLock<()> = RwLock::new(());

fn spawning() -> RwLockReadGuard<'static, ()> {
    FORK_GUARD.read().unwrap_or_else(|e| e.into_inner())
}

fn opening_in_process() -> RwLockWriteGuard<'static, ()> {
    FORK_GUARD.write().unwrap_or_else(|e| e.into_inner())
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

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("erasure-mpi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("s.toml"), SCENARIO).unwrap();
    d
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

/// Every dataset (as exact bits, in every group) and root attribute of an HDF5 file, `command`
/// left out, in a sorted, printable form: two files give equal lists iff their contents agree
/// bit for bit.
fn contents(path: &Path) -> Vec<(String, String)> {
    let _guard = opening_in_process();
    let file = hdf5::File::open(path).unwrap();
    let mut out = Vec::new();
    for name in file.attr_names().unwrap() {
        if name == "command" {
            continue;
        }
        let attr = file.attr(&name).unwrap();
        let value = match attr.dtype().unwrap().to_descriptor().unwrap() {
            TypeDescriptor::Unsigned(_) => attr.read_scalar::<u64>().unwrap().to_string(),
            _ => attr.read_scalar::<VarLenUnicode>().unwrap().to_string(),
        };
        out.push((format!("@{name}"), value));
    }
    for group in file.groups().unwrap() {
        for ds in group.datasets().unwrap() {
            let value = match ds.dtype().unwrap().to_descriptor().unwrap() {
                TypeDescriptor::Float(_) => format!(
                    "{:?} {:x?}",
                    ds.shape(),
                    ds.read_raw::<f64>()
                        .unwrap()
                        .iter()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                ),
                TypeDescriptor::Unsigned(IntSize::U1) => {
                    format!("{:?} u8 {:?}", ds.shape(), ds.read_raw::<u8>().unwrap())
                }
                TypeDescriptor::Unsigned(_) => {
                    format!("{:?} {:?}", ds.shape(), ds.read_raw::<u64>().unwrap())
                }
                TypeDescriptor::Integer(_) => {
                    format!("{:?} {:?}", ds.shape(), ds.read_raw::<i64>().unwrap())
                }
                other => panic!("{}: unexpected type {other:?}", ds.name()),
            };
            let units: VarLenUnicode = ds.attr("units").unwrap().read_scalar().unwrap();
            out.push((ds.name(), format!("{value} [{units}]")));
        }
    }
    out.sort();
    out
}

/// The JSON without provenance's command line.
fn json_without_command(text: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    let provenance = v["provenance"]
        .as_object_mut()
        .expect("a provenance object");
    assert!(provenance.remove("command").is_some());
    v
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

/// `erasure run s.toml --threads 1 EXTRA --out FILE` (table) and `... --json --out FILE.json.h5`
/// under `ranks`, against the one-process run: JSON, table and both files bit for bit, nothing
/// printed twice, the ranks named on stderr.
fn same_as_one_process(dir: &Path, extra: &[&str], ranks: &[usize]) {
    let with = |out: &str, json: bool| {
        let mut a = vec!["run", "s.toml", "--threads", "1"];
        a.extend_from_slice(extra);
        if json {
            a.push("--json");
        }
        a.extend_from_slice(&["--out", out]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let (one_table, _) = ok(dir, None, &strs(&with("one.h5", false)));
    let (one_json, _) = ok(dir, None, &strs(&with("one-json.h5", true)));
    let one = contents(&dir.join("one.h5"));
    assert!(one.len() > 20, "the comparison sees the datasets: {one:?}");
    assert_eq!(contents(&dir.join("one-json.h5")), one);
    if extra.contains(&"--per-star") {
        assert!(
            one.iter().any(|(name, _)| name == "/stars/x_kpc_km_s"),
            "the per-star rows are compared: {one:?}"
        );
    }

    // Control: the comparison can fail (another seed changes datasets, JSON and the attribute).
    let mut seed7 = with("seed7.h5", false);
    seed7.extend(["--seed".to_string(), "7".to_string()]);
    ok(dir, Some(2), &strs(&seed7));
    assert_ne!(contents(&dir.join("seed7.h5")), one);

    for &k in ranks {
        let out = format!("k{k}.h5");
        let (table, stderr) = ok(dir, Some(k), &strs(&with(&out, false)));
        assert_eq!(
            table_without_written(&table),
            table_without_written(&one_table),
            "{k} ranks: the table"
        );
        assert_eq!(contents(&dir.join(&out)), one, "{k} ranks: {out}");
        let out = format!("k{k}-json.h5");
        let (json, _) = ok(dir, Some(k), &strs(&with(&out, true)));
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
    }
}

#[test]
fn one_two_and_three_ranks_equal_one_process_bit_for_bit() {
    let dir = tmpdir("equal");
    same_as_one_process(&dir, &[], &[1, 2, 3]);
}

#[test]
fn per_star_rows_over_ranks_equal_one_process_bit_for_bit() {
    let dir = tmpdir("per-star");
    same_as_one_process(&dir, &["--per-star"], &[2, 3]);
}

#[test]
fn more_ranks_than_stars_leaves_a_rank_empty_and_changes_no_bit() {
    // 3 ranks over 2 stars: rank 0 runs [0, 0), rank 1 [0, 1), rank 2 [1, 2).
    let dir = tmpdir("empty");
    same_as_one_process(&dir, &["--stars", "2", "--per-star"], &[3]);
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
