//! Faults while a command runs: a disk that is full or fills, a directory removed under the
//! run, signals during the computation and during the final write, a process killed mid-write,
//! a failing or closed stdout.

use super::*;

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
