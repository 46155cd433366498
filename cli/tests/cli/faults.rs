//! Fault tests: the built binary run by a hostile user, in a temporary directory,
//! on tiny scenarios (each test a few seconds at most). Every defect of the issue is here as a
//! regression test: outputs that would destroy data are refused and leave the directory as it
//! was, a full disk is named plainly and loses only the file, signals leave no temporary file
//! behind, a failed stdout is an error, and huge or NaN-making inputs are refused before any work.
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

const BIN: &str = env!("CARGO_BIN_EXE_erasure");

/// A run of 2 stars for 50 Myr with subhaloes of one mass decade (0.6 s of CPU, most of it the
/// analytic tidal D_II), with 20 output times so that its JSON is longer than two pages.
const TINY_RUN: &str = "seed = 7\n[subhaloes]\nmass_min_msun = 1e9\n[ensemble]\nstars = 2\nduration_gyr = 0.05\noutput_interval_myr = 2.5\n";

/// The same over the fiducial five mass decades: about 3 s of CPU, so a signal sent 0.4 s
/// after the start certainly arrives during the computation.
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

/// A 64 kB tmpfs, unmounted on drop; None (with a message) where mounting is not allowed.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount() -> Option<SmallDisk> {
        let dir = tempfile::tempdir().ok()?;
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: cannot mount a 64 kB tmpfs here (needs root)");
            return None;
        }
        Some(SmallDisk { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Write zeros until the disk is full.
    fn fill(&self) {
        let mut f = std::fs::File::create(self.path().join("fill")).unwrap();
        let block = [0u8; 4096];
        while f.write_all(&block).is_ok() {}
        let _ = f.sync_all();
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

#[test]
fn a_full_disk_is_refused_before_the_computation() {
    let Some(disk) = SmallDisk::mount() else {
        return;
    };
    disk.fill();
    let before = listing(disk.path());
    let dir = workdir();
    let target = disk.path().join("x.h5");
    let out = erasure(
        dir.path(),
        &["run", "s.toml", "--out", target.to_str().unwrap()],
    );
    assert_refused(&out, &["no space left on device", "x.h5"]);
    // Refused up front: no results printed, so nothing was computed.
    assert!(out.stdout.is_empty(), "it computed before refusing");
    assert_eq!(
        listing(disk.path()),
        before,
        "a file was created on the full disk"
    );
}

#[test]
fn a_disk_that_fills_during_the_run_loses_only_the_file() {
    let Some(disk) = SmallDisk::mount() else {
        return;
    };
    let dir = workdir();
    let target = disk.path().join("x.h5");
    // The process blocks in printing its results, after the free-space check and before the
    // HDF5 write; the disk is filled then.
    let (child, mut reader, mut json) = paused_before_the_write(dir.path(), &target);
    disk.fill();
    let before = listing(disk.path());
    reader.read_to_end(&mut json).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_refused(
        &out,
        &["no space left on device", "nothing was written under"],
    );
    assert!(
        !stderr(&out).contains("HDF5-DIAG"),
        "an HDF5 dump: {}",
        stderr(&out)
    );
    let value: serde_json::Value =
        serde_json::from_slice(&json).expect("the whole JSON was printed before the write");
    assert!(value["series"].is_array() || value.is_object());
    assert_eq!(
        listing(disk.path()),
        before,
        "a partial or temporary file was left"
    );
}

/// `erasure run s.toml --json --out TARGET` with stdout a one-page pipe: returns once the
/// process has started printing its results (after the output check and the computation,
/// before the HDF5 write, which waits until the rest is read: the JSON is longer than two
/// pages), with the reader and the byte read.
fn paused_before_the_write(dir: &Path, target: &Path) -> (Child, std::io::PipeReader, Vec<u8>) {
    let (mut reader, writer) = std::io::pipe().unwrap();
    {
        use std::os::fd::AsRawFd;
        // SAFETY: F_SETPIPE_SZ on a pipe we own.
        unsafe { libc::fcntl(writer.as_raw_fd(), libc::F_SETPIPE_SZ, 4096) };
    }
    let child = Command::new(BIN)
        .args(["run", "s.toml", "--json", "--out", target.to_str().unwrap()])
        .current_dir(dir)
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 1];
    reader.read_exact(&mut first).unwrap();
    (child, reader, first.to_vec())
}

#[test]
fn an_output_directory_removed_during_the_run_loses_only_the_file() {
    let dir = workdir();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let (child, mut reader, mut json) = paused_before_the_write(dir.path(), &sub.join("x.h5"));
    std::fs::remove_dir(&sub).unwrap();
    reader.read_to_end(&mut json).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_refused(&out, &["sub/x.h5", "directory"]);
    serde_json::from_slice::<serde_json::Value>(&json).expect("the whole JSON was printed");
    assert!(!sub.exists());
}

#[test]
fn signals_during_the_computation_leave_the_directory_as_it_was() {
    let dir = workdir();
    let before = listing(dir.path());
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGKILL] {
        let child = spawn(dir.path(), &["run", "slow.toml", "--out", "x.h5"]);
        std::thread::sleep(Duration::from_millis(400));
        // SAFETY: signalling our own child.
        unsafe { libc::kill(child.id() as libc::pid_t, signal) };
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.signal(),
            Some(signal),
            "{:?} {}",
            out.status,
            stderr(&out)
        );
        assert_eq!(listing(dir.path()), before, "signal {signal} left a file");
    }
}

/// Run `erasure run s.toml --out x.h5` under strace with the rename of the finished file held
/// for 3 s; returns the child and the temporary file once it has existed for 200 ms (the
/// write's, not the free-space check's, which lives for microseconds). None without strace.
fn held_write(dir: &Path) -> Option<(Child, PathBuf)> {
    let strace = Command::new("strace").arg("-V").output();
    if !strace.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: strace is not installed");
        return None;
    }
    let calls = "rename,renameat,renameat2";
    let mut child = Command::new("strace")
        .args(["-f", "-qq", "-o", "/dev/null", "-e"])
        .arg(format!("trace={calls}"))
        .arg("-e")
        .arg(format!("inject={calls}:delay_enter=3000000"))
        .args([BIN, "run", "s.toml", "--out", "x.h5"])
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut seen: Option<(PathBuf, Instant)> = None;
    while Instant::now() < deadline {
        let tmp = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.path())
            .find(|p| p.to_string_lossy().contains(".x.h5.erasure-tmp-"));
        match (&seen, tmp) {
            (Some((p, t)), Some(q)) if *p == q && t.elapsed() > Duration::from_millis(200) => {
                return Some((child, q));
            }
            (Some((p, _)), Some(q)) if *p == q => {}
            (_, Some(q)) => seen = Some((q, Instant::now())),
            (_, None) => seen = None,
        }
        if let Ok(Some(status)) = child.try_wait() {
            eprintln!("skipped: strace could not hold the write (ptrace not allowed?): {status:?}");
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    panic!("the write's temporary file never appeared");
}

fn pid_of(tmp: &Path) -> libc::pid_t {
    let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
    name.rsplit('-').next().unwrap().parse().unwrap()
}

#[test]
fn sigint_and_sigterm_during_the_write_remove_the_temporary_file() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let dir = workdir();
        let before = listing(dir.path());
        let Some((mut child, tmp)) = held_write(dir.path()) else {
            return;
        };
        // SAFETY: signalling the erasure process under our strace child.
        unsafe { libc::kill(pid_of(&tmp), signal) };
        let _ = child.wait();
        assert!(!tmp.exists(), "signal {signal} left {}", tmp.display());
        assert_eq!(listing(dir.path()), before, "signal {signal} left a file");
    }
}

#[test]
fn a_write_killed_by_sigkill_is_reported_by_the_next_run() {
    let dir = workdir();
    let Some((mut child, tmp)) = held_write(dir.path()) else {
        return;
    };
    // SAFETY: signalling the erasure process under our strace child.
    unsafe { libc::kill(pid_of(&tmp), libc::SIGKILL) };
    let _ = child.wait();
    assert!(
        tmp.exists(),
        "SIGKILL cannot clean up; the stale file should be there"
    );
    let out = erasure(dir.path(), &["run", "s.toml", "--out", "x.h5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains(&*tmp.file_name().unwrap().to_string_lossy()),
        "{err}"
    );
    assert!(err.contains("no longer running"), "{err}");
    assert!(tmp.exists(), "the stale file was deleted unasked");
    assert!(is_hdf5(&dir.path().join("x.h5")));
}

#[test]
fn a_stale_temporary_file_of_a_dead_process_is_reported_not_deleted() {
    let dir = workdir();
    // A PID that certainly ended: a child we waited for.
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let stale = dir.path().join(format!(".x.h5.erasure-tmp-{pid}"));
    std::fs::write(&stale, b"partial").unwrap();
    let out = erasure(dir.path(), &["run", "s.toml", "--out", "x.h5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!(".x.h5.erasure-tmp-{pid}")),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(&stale).unwrap(), b"partial");
}

#[test]
fn a_failing_stdout_is_an_error_and_a_closed_pipe_is_quiet() {
    let dir = workdir();
    let full = Command::new(BIN)
        .args(["run", "s.toml"])
        .current_dir(dir.path())
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_refused(
        &full,
        &[
            "cannot write the results to stdout",
            "No space left on device",
        ],
    );
    // A closed stdout: refused before any work.
    let closed = Command::new("sh")
        .args(["-c", "exec \"$0\" run s.toml >&-", BIN])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_refused(&closed, &["stdout is closed"]);
    // A reader that stops early: SIGPIPE's default action, nothing on stderr.
    let mut child = Command::new(BIN)
        .args(["run", "s.toml"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
}

#[test]
fn huge_sizes_are_refused_before_any_work() {
    let dir = workdir();
    let cases: [(&str, &[&str]); 6] = [
        (
            "[ensemble]\nstars = 1000000000000000\n",
            &["ensemble.stars", "1e13"],
        ),
        (
            "[ensemble]\nduration_gyr = 1e9\n",
            &["ensemble.duration_gyr", "output times"],
        ),
        (
            "[ensemble]\noutput_interval_myr = 1e-9\n",
            &["ensemble.output_interval_myr"],
        ),
        (
            "[ensemble]\nsteps_per_libration = 18446744073709551615\n",
            &["ensemble.steps_per_libration", "1048576"],
        ),
        (
            "[flyby]\ngrid_masses = 100000\ngrid_impact_parameters = 100000\ngrid_speeds = 100000\n",
            &["flyby.grid_masses", "perturbed orbits"],
        ),
        (
            "[subhaloes]\nvelocity_dispersion_km_s = 1e-300\n",
            &["velocity_dispersion_km_s"],
        ),
    ];
    for (text, words) in cases {
        std::fs::write(dir.path().join("h.toml"), text).unwrap();
        let started = Instant::now();
        let out = erasure(dir.path(), &["run", "h.toml"]);
        assert_refused(&out, words);
        // Refused at validation, in milliseconds; 5 s leaves room for a loaded machine (the
        // defects were an allocation abort and runs that never end).
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{text}: {:?}",
            started.elapsed()
        );
    }
    let out = erasure(dir.path(), &["run", "--stars", "1000000000000000"]);
    assert_refused(&out, &["--stars", "ensemble.stars"]);
    // /dev/zero is read up to the 4 MiB limit, not into the memory.
    let out = erasure(dir.path(), &["analytic", "/dev/zero"]);
    assert_refused(&out, &["/dev/zero", "4 MiB"]);
}

#[test]
fn thread_and_star_flags_are_checked_and_capped() {
    let dir = workdir();
    for (flag, value) in [
        ("--threads", "-1"),
        ("--stars", "-3"),
        ("--threads", "0"),
        ("--stars", "0"),
    ] {
        let out = erasure(dir.path(), &["run", "s.toml", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        assert!(
            stderr(&out).contains(flag),
            "{flag} {value}: {}",
            stderr(&out)
        );
    }
    let cores = std::thread::available_parallelism().unwrap().get();
    let out = erasure(dir.path(), &["run", "s.toml", "--threads", "10000"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!("using {cores}")),
        "{}",
        stderr(&out)
    );
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains(&format!("{cores} threads")), "{table}");
}

#[test]
fn values_that_would_give_nan_are_refused_naming_the_key() {
    let dir = workdir();
    for (key, value) in [
        ("einasto_alpha", "0.01"),
        ("mass_max_msun", "1e300"),
        ("mass_function_slope", "1e6"),
        ("scale_radius_factor", "1e-300"),
        ("velocity_dispersion_km_s", "1e-300"),
        ("mass_min_msun", "5e-324"),
    ] {
        std::fs::write(
            dir.path().join("n.toml"),
            format!("[subhaloes]\n{key} = {value}\n"),
        )
        .unwrap();
        for command in ["analytic", "run"] {
            let started = Instant::now();
            let out = erasure(dir.path(), &[command, "n.toml", "--json"]);
            assert_refused(&out, &[&format!("subhaloes.{key}")]);
            assert!(
                out.stdout.is_empty(),
                "{command} {key}: printed {:?}",
                out.stdout.len()
            );
            // Refused at validation (the defects: NaN results, or hours of quadrature).
            assert!(
                started.elapsed() < Duration::from_secs(5),
                "{key}: {:?}",
                started.elapsed()
            );
        }
    }
}

#[test]
fn causes_are_not_repeated() {
    let dir = workdir();
    let out = erasure(dir.path(), &["analytic", "missing.toml"]);
    assert_refused(&out, &["missing.toml", "No such file"]);
    let err = stderr(&out);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

/// `erasure ARGS` under `sh -c "ulimit LIMIT; ..."` in `dir` (a resource limit for the child
/// only).
fn erasure_limited(dir: &Path, limit: &str, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit {limit} && exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs")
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
fn a_file_size_limit_is_named_and_leaves_the_old_file_and_no_temporary() {
    let dir = workdir();
    std::fs::write(dir.path().join("old.h5"), b"old contents").unwrap();
    let before = listing(dir.path());
    // 10 kB: below the 2-star run file's 36 kB estimate, so refused before the run
    let out = erasure_limited(
        dir.path(),
        "-f 10",
        &["run", "s.toml", "--out", "old.h5", "--force"],
    );
    assert_refused(&out, &["old.h5", "file-size limit", "ulimit -f"]);
    assert_eq!(
        listing(dir.path()),
        before,
        "the old file or a temporary file changed"
    );
}

#[test]
fn a_memory_limit_is_named_before_the_run_instead_of_an_abort() {
    let dir = workdir();
    let args = [
        "run",
        "--stars",
        "300000",
        "--set",
        "ensemble.duration_gyr=0.1",
        "--threads",
        "1",
        "--checkpoint",
        "c.h5",
        "--checkpoint-every-gyr",
        "1",
    ];
    for limit in ["-v 120000", "-v 40000"] {
        let before = listing(dir.path());
        let out = erasure_limited(dir.path(), limit, &args);
        assert_refused(
            &out,
            &["RLIMIT_AS (ulimit -v)", "this process already maps"],
        );
        assert!(
            !stderr(&out).contains("memory allocation of"),
            "{}",
            stderr(&out)
        );
        assert_eq!(listing(dir.path()), before, "ulimit {limit} left a file");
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
