//! Fault tests: the built binary run by a hostile user, in a temporary directory,
//! on tiny scenarios (each test a few seconds at most): outputs that would destroy data are
//! refused and leave the directory as it was (here), a full disk is named plainly and loses only
//! the file, signals leave no temporary file behind, a failed stdout is an error
//! (`interruptions`), and huge or NaN-making inputs are refused before any work (`limits`).
//!
//! Two kinds of test need the machine's help and are skipped, with a message on stderr, where
//! it is not given: the full-disk tests mount a 64 kB tmpfs (root, as on CI), and the tests that
//! interrupt the final write use `strace` to hold the write's `rename` for 3 s, so that the
//! signal certainly arrives while the temporary file exists.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod interruptions;
mod limits;

const BIN: &str = env!("CARGO_BIN_EXE_erasure");

/// A run of 2 stars for 50 Myr with subhaloes of one mass decade (0.6 s of CPU, most of it the
/// analytic tidal D_II), with 20 output times so that its JSON is longer than two pages.
const TINY_RUN: &str = "seed = 7\n[subhaloes]\nmass_min_msun = 1e9\n[ensemble]\nstars = 2\nduration_gyr = 0.05\noutput_interval_myr = 2.5\n";

/// A run of minutes whatever the sampler (2e5 fiducial stars for 8 Gyr), always killed long
/// before it ends.
const SLOW_RUN: &str = "seed = 7\n[ensemble]\nstars = 200000\n";

/// A flyby grid of 2 orbits.
const TINY_GRID: &str = "seed = 7\n[flyby]\ngrid_masses = 1\ngrid_impact_parameters = 2\ngrid_speeds = 1\ngrid_slow_angles = 1\n";

fn erasure(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the erasure binary runs")
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the erasure binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Name -> (kind, size, mode, modification time, content hash) of every entry of `dir`.
fn listing(dir: &Path) -> BTreeMap<String, (String, u64, u32, i64, u64)> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let m = std::fs::symlink_metadata(e.path()).unwrap();
            let t = m.file_type();
            let kind = if t.is_symlink() {
                format!(
                    "symlink -> {}",
                    std::fs::read_link(e.path()).unwrap().display()
                )
            } else if t.is_file() {
                "file".into()
            } else if t.is_dir() {
                "dir".into()
            } else if t.is_fifo() {
                "fifo".into()
            } else {
                "other".into()
            };
            let hash = if t.is_file() {
                std::fs::read(e.path())
                    .unwrap()
                    .iter()
                    .fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
                        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
                    })
            } else {
                0
            };
            (
                e.file_name().to_string_lossy().into_owned(),
                (
                    kind,
                    m.len(),
                    m.mode(),
                    m.mtime_nsec() + 1_000_000_000 * m.mtime(),
                    hash,
                ),
            )
        })
        .collect()
}

fn workdir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), TINY_RUN).unwrap();
    std::fs::write(dir.path().join("g.toml"), TINY_GRID).unwrap();
    std::fs::write(dir.path().join("slow.toml"), SLOW_RUN).unwrap();
    dir
}

fn is_hdf5(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89HDF\r\n\x1a\n"))
}

fn assert_refused(out: &Output, words: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(1),
        "exit code; stderr: {}",
        stderr(out)
    );
    let err = stderr(out);
    for w in words {
        assert!(err.contains(w), "`{w}` missing from: {err}");
    }
    assert!(!err.contains("panicked"), "a panic: {err}");
}

#[test]
fn the_scenario_file_is_never_the_output() {
    let dir = workdir();
    std::os::unix::fs::symlink("s.toml", dir.path().join("link.toml")).unwrap();
    std::fs::hard_link(dir.path().join("s.toml"), dir.path().join("hard.toml")).unwrap();
    let before = listing(dir.path());
    for args in [
        &["run", "s.toml", "--out", "s.toml"][..],
        &["run", "s.toml", "--out", "./s.toml"],
        &["run", "s.toml", "--out", "link.toml"],
        &["run", "link.toml", "--out", "s.toml"],
        &["run", "s.toml", "--out", "hard.toml"],
        &["flyby-grid", "g.toml", "--out", "g.toml"],
    ] {
        let out = erasure(dir.path(), args);
        assert_refused(&out, &["the scenario file this command read"]);
        assert_eq!(
            listing(dir.path()),
            before,
            "{args:?} changed the directory"
        );
    }
}

#[test]
fn special_files_and_directories_are_refused_and_left_alone() {
    let dir = workdir();
    let fifo = dir.path().join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::os::unix::fs::symlink("missing.h5", dir.path().join("dangling.h5")).unwrap();
    let before = listing(dir.path());
    for (target, words) in [
        ("/dev/null", "a device"),
        ("fifo", "a FIFO"),
        ("sub", "a directory"),
        ("sub/", "not a file name"),
        (".", "not a file name"),
        ("dangling.h5", "symlink to a missing file"),
        ("nowhere/x.h5", "directory"),
    ] {
        let out = erasure(dir.path(), &["run", "s.toml", "--out", target]);
        assert_refused(&out, &[target.trim_end_matches('/'), words]);
        assert_eq!(
            listing(dir.path()),
            before,
            "--out {target} changed the directory"
        );
    }
    let null = std::fs::metadata("/dev/null").unwrap();
    assert!(null.file_type().is_char_device(), "/dev/null was replaced");
}

#[test]
fn with_force_symlinks_are_written_through_and_the_mode_is_kept() {
    let dir = workdir();
    let file = dir.path().join("m.h5");
    std::fs::write(&file, b"old").unwrap();
    std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).unwrap();
    std::os::unix::fs::symlink("m.h5", dir.path().join("l.h5")).unwrap();
    let out = erasure(dir.path(), &["run", "s.toml", "--out", "l.h5", "--force"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let link = std::fs::symlink_metadata(dir.path().join("l.h5")).unwrap();
    assert!(link.file_type().is_symlink(), "the symlink was replaced");
    assert!(is_hdf5(&file), "the symlink's target was not written");
    let mode = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "the mode of the replaced file");
    // A read-only file is not replaced.
    std::fs::write(dir.path().join("ro.h5"), b"keep").unwrap();
    std::fs::set_permissions(
        dir.path().join("ro.h5"),
        std::fs::Permissions::from_mode(0o444),
    )
    .unwrap();
    let out = erasure(dir.path(), &["run", "s.toml", "--out", "ro.h5", "--force"]);
    assert_refused(&out, &["read-only"]);
    assert_eq!(std::fs::read(dir.path().join("ro.h5")).unwrap(), b"keep");
}

#[test]
fn a_creatable_long_name_can_be_written() {
    let dir = workdir();
    let name = "n".repeat(253);
    let out = erasure(dir.path(), &["run", "s.toml", "--out", &name]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(is_hdf5(&dir.path().join(&name)));
    let names: Vec<String> = listing(dir.path()).into_keys().collect();
    assert_eq!(names.len(), 4, "only the new file appeared: {names:?}");
}

#[test]
fn flyby_grid_writes_no_file_unless_asked() {
    let dir = workdir();
    let before = listing(dir.path());
    for args in [
        &["flyby-grid", "g.toml"][..],
        &["flyby-grid", "g.toml", "--json"],
    ] {
        let out = erasure(dir.path(), args);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(!out.stdout.is_empty());
        assert_eq!(listing(dir.path()), before, "{args:?} wrote a file");
    }
    // With --out it does write, after printing the table.
    let out = erasure(dir.path(), &["flyby-grid", "g.toml", "--out", "grid.h5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(is_hdf5(&dir.path().join("grid.h5")));
}

#[test]
fn an_existing_output_is_replaced_only_with_force() {
    let dir = workdir();
    let run = ["run", "s.toml", "--out", "x.h5"];
    let grid = ["flyby-grid", "g.toml", "--out", "x.h5"];
    let scan = ["scan", "s.toml", "--vary", "seed=1,2", "--out", "x.h5"];
    let first = erasure(dir.path(), &run);
    assert!(first.status.success(), "{}", stderr(&first));
    for args in [&run[..], &grid, &scan] {
        let before = listing(dir.path());
        let out = erasure(dir.path(), args);
        assert_refused(&out, &["x.h5", "the file exists", "--force"]);
        assert!(out.stdout.is_empty(), "{args:?} computed before refusing");
        assert_eq!(
            listing(dir.path()),
            before,
            "{args:?} changed the directory"
        );
    }
    let out = erasure(
        dir.path(),
        &["flyby-grid", "g.toml", "--out", "x.h5", "--force"],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(is_hdf5(&dir.path().join("x.h5")));
}

#[test]
fn parts_and_scenarios_are_never_replaced_by_another_kind_even_with_force() {
    let dir = workdir();
    let part = ["run", "s.toml", "--star-range", "0..2", "--partial", "p.h5"];
    let out = erasure(dir.path(), &part);
    assert!(out.status.success(), "{}", stderr(&out));
    std::fs::write(dir.path().join("other.toml"), TINY_GRID).unwrap();
    let before = listing(dir.path());
    for (args, says) in [
        (
            &["run", "s.toml", "--out", "p.h5", "--force"][..],
            "job-array part",
        ),
        (
            &["merge", "p.h5", "--out", "p.h5", "--force"],
            "is the part",
        ),
        (
            &["flyby-grid", "g.toml", "--out", "other.toml", "--force"],
            "a scenario file",
        ),
    ] {
        let out = erasure(dir.path(), args);
        assert_refused(&out, &[says]);
        assert_eq!(
            listing(dir.path()),
            before,
            "{args:?} changed the directory"
        );
    }
    // a part replaced by a part is the same kind: allowed with --force
    let mut again = part.to_vec();
    again.push("--force");
    let out = erasure(dir.path(), &again);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn symlink_loops_links_to_fifos_and_pseudo_files_are_named_for_what_they_are() {
    let dir = workdir();
    std::os::unix::fs::symlink("loop_b", dir.path().join("loop_a")).unwrap();
    std::os::unix::fs::symlink("loop_a", dir.path().join("loop_b")).unwrap();
    assert!(
        Command::new("mkfifo")
            .arg(dir.path().join("fifo"))
            .status()
            .unwrap()
            .success()
    );
    std::os::unix::fs::symlink("fifo", dir.path().join("to_fifo")).unwrap();
    let before = listing(dir.path());
    for (target, says) in [
        ("loop_a", "a symlink loop"),
        ("to_fifo", "a symlink (fifo) to a FIFO"),
        (
            "/sys/kernel/erasure-test.h5",
            "cannot create a file in its directory",
        ),
    ] {
        if target.starts_with("/sys") && !Path::new("/sys/kernel").is_dir() {
            eprintln!("skipped {target}: no sysfs here");
            continue;
        }
        let out = erasure(dir.path(), &["run", "s.toml", "--out", target]);
        assert_refused(&out, &[target, says]);
        assert!(!stderr(&out).contains("missing file"), "{}", stderr(&out));
        assert!(!stderr(&out).contains("no space left"), "{}", stderr(&out));
        assert_eq!(
            listing(dir.path()),
            before,
            "--out {target} changed the directory"
        );
    }
}

#[test]
fn figures_refuse_a_bad_or_occupied_directory_before_computing() {
    let dir = workdir();
    std::os::unix::fs::symlink("missing/figs", dir.path().join("dangling")).unwrap();
    std::fs::create_dir(dir.path().join("used")).unwrap();
    std::fs::write(dir.path().join("used/fig_orbits.png"), b"mine").unwrap();
    let before = listing(dir.path());
    let started = Instant::now();
    for (target, says) in [
        ("dangling", "a symlink to a missing directory"),
        ("s.toml", "not a directory"),
        ("used", "fig_orbits.png"),
        ("/sys/kernel/erasure-figures", "cannot create the directory"),
    ] {
        if target.starts_with("/sys") && !Path::new("/sys/kernel").is_dir() {
            eprintln!("skipped {target}: no sysfs here");
            continue;
        }
        let out = erasure(dir.path(), &["figures", "--quick", "--out", target]);
        assert_refused(&out, &[target, says]);
        assert_eq!(
            listing(dir.path()),
            before,
            "--out {target} changed the directory"
        );
    }
    // the quick figures take minutes: four refusals in seconds computed nothing
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(
        std::fs::read(dir.path().join("used/fig_orbits.png")).unwrap(),
        b"mine"
    );
}

#[test]
fn resume_and_merge_name_a_missing_or_foreign_file_in_one_line() {
    let dir = workdir();
    let out = erasure(dir.path(), &["run", "s.toml", "--out", "run.h5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    for (args, says) in [
        (
            &["resume", "nothere.h5"][..],
            "erasure: error: nothere.h5: no such file\n",
        ),
        (
            &["merge", "nothere.h5", "--out", "m.h5"],
            "erasure: error: nothere.h5: no such file\n",
        ),
        (&["resume", "s.toml"], "s.toml: not an HDF5 file ("),
        (
            &["merge", "s.toml", "--out", "m.h5"],
            "s.toml: not an HDF5 file (",
        ),
        (&["resume", "run.h5"], "run.h5: not an erasure checkpoint"),
        (
            &["merge", "run.h5", "--out", "m.h5"],
            "run.h5: not an erasure part",
        ),
    ] {
        let out = erasure(dir.path(), args);
        assert_refused(&out, &[says]);
        let err = stderr(&out);
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("HDF5-DIAG") && !err.contains("H5F"), "{err}");
    }
}
