//! Checkpoints and faults: `erasure run --checkpoint FILE
//! --checkpoint-every-gyr X` and `erasure resume FILE`.
//!
//! The bit-identity tests kill or signal a real child process mid-run, resume it, and compare
//! every HDF5 dataset and root attribute (as exact bits, `command` aside) and the `--json`
//! (provenance's command line aside) with one uninterrupted run of the ordinary star-major
//! path (no checkpoint). Each checks that what it resumed from was a genuine mid-run state (the
//! resume reports how many output times every star had reached; fewer than all, and the killed
//! run left no output). The refusals are each checked to name the file and to leave it as it
//! was; the faults (a missing or vanishing directory, a full disk on a small tmpfs where the
//! machine allows mounting one) to stop the run by name and leave no partial file. One scenario of 12000 stars over 2 Gyr (16 output times; about 1 s of CPU a run), so the
//! file runs in about 10 s on 2 cores.

use hdf5::types::VarLenUnicode;
use std::io::{BufRead, BufReader};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::common;
use common::{contents, erasure, json_without_command, opening_in_process, refused, spawning};

fn tmpdir(name: &str) -> PathBuf {
    common::tmpdir("ckpt", name, SCENARIO)
}

const SCENARIO: &str = r#"
seed = 9090
[ensemble]
stars = 12000
duration_gyr = 2
output_interval_myr = 125
"#;

/// The output times of SCENARIO.
const TIMES: usize = 16;

fn spawn(dir: &Path, args: &[&str]) -> Child {
    let _guard = spawning();
    Command::new(env!("CARGO_BIN_EXE_erasure"))
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the erasure binary runs")
}

/// (stdout, stderr) of a command that must succeed.
fn ok(dir: &Path, args: &[&str]) -> (String, String) {
    let out = erasure(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "erasure {args:?} failed: {stderr}");
    (String::from_utf8(out.stdout).unwrap(), stderr)
}

fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before {} appeared",
                path.display()
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The uninterrupted run (star-major, no checkpoint): its JSON and its file's contents.
fn uninterrupted() -> &'static (serde_json::Value, Vec<(String, String)>) {
    static RUN: OnceLock<(serde_json::Value, Vec<(String, String)>)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tmpdir("reference");
        let (json, _) = ok(
            &dir,
            &[
                "run",
                "s.toml",
                "--threads",
                "2",
                "--out",
                "full.h5",
                "--json",
            ],
        );
        let result = (json_without_command(&json), contents(&dir.join("full.h5")));
        std::fs::remove_dir_all(&dir).unwrap();
        result
    })
}

/// `erasure resume FILE`: asserts it reports a genuine mid-run state (fewer than all output
/// times reached), that the result equals the uninterrupted run bit for bit, and that the
/// checkpoint is removed at the end. Returns the output times the checkpoint had reached.
fn resume_and_compare(dir: &Path, checkpoint: &str, out: &str) -> usize {
    let (json, stderr) = ok(dir, &["resume", checkpoint, "--threads", "2"]);
    let reached: usize = stderr
        .split_once("output times)")
        .and_then(|(head, _)| head.rsplit_once('('))
        .and_then(|(_, tail)| tail.split_whitespace().next())
        .and_then(|k| k.parse().ok())
        .unwrap_or_else(|| panic!("no resume notice in: {stderr}"));
    assert!(
        stderr.contains(&format!("({reached} of {TIMES} output times)")),
        "{stderr}"
    );
    assert!(
        reached < TIMES,
        "resumed from the end, not mid-run: {stderr}"
    );
    let (json_ref, contents_ref) = uninterrupted();
    assert_eq!(&json_without_command(&json), json_ref, "the JSON differs");
    let got = contents(&dir.join(out));
    assert_eq!(got.len(), contents_ref.len());
    for (a, b) in got.iter().zip(contents_ref) {
        assert_eq!(a, b, "{out} differs from the uninterrupted run");
    }
    assert!(!dir.join(checkpoint).exists(), "the checkpoint is removed");
    reached
}

const CHECKPOINTED: [&str; 11] = [
    "run",
    "s.toml",
    "--threads",
    "2",
    "--out",
    "out.h5",
    "--json",
    "--checkpoint",
    "ck.h5",
    "--checkpoint-every-gyr",
    "0.25",
];

#[test]
fn sigkill_mid_run_then_resume_equals_an_uninterrupted_run_bit_for_bit() {
    let dir = tmpdir("kill");
    let mut child = spawn(&dir, &CHECKPOINTED);
    wait_for(&dir.join("ck.h5"), &mut child);
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "{status}");
    assert!(!dir.join("out.h5").exists(), "killed before the end");

    // corrupted copies are refused by name and left as they were
    let good = std::fs::read(dir.join("ck.h5")).unwrap();
    let mut cases: Vec<(&str, Vec<u8>)> = vec![("truncated.h5", good[..good.len() / 2].to_vec())];
    let find = |needle: &[u8]| {
        good.windows(needle.len())
            .position(|w| w == needle)
            .unwrap_or_else(|| {
                panic!(
                    "{:?} not in the checkpoint",
                    String::from_utf8_lossy(needle)
                )
            })
    };
    for (name, at) in [
        ("flip_scenario.h5", find(b"seed = 9090") + 7),
        ("flip_json.h5", find(b"\"per_time\"") + 3),
        ("flip_stars.h5", good.len() / 2),
    ] {
        let mut bytes = good.clone();
        bytes[at] ^= 0x01;
        cases.push((name, bytes));
    }
    for (name, bytes) in &cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        let err = refused(&dir, &["resume", name]);
        assert!(
            err.contains(name) && err.contains("not a usable erasure checkpoint"),
            "{name}: {err}"
        );
        assert_eq!(
            &std::fs::read(dir.join(name)).unwrap(),
            bytes,
            "{name} changed"
        );
    }
    for name in ["flip_scenario.h5", "flip_json.h5", "flip_stars.h5"] {
        let err = refused(&dir, &["resume", name]);
        assert!(
            err.contains("CRC-32") && err.contains("corrupted"),
            "{name}: {err}"
        );
    }

    // another version
    std::fs::write(dir.join("version.h5"), &good).unwrap();
    {
        let _guard = opening_in_process();
        let file = hdf5::File::open_rw(dir.join("version.h5")).unwrap();
        file.delete_attr("version").unwrap();
        file.new_attr::<VarLenUnicode>()
            .create("version")
            .unwrap()
            .write_scalar(&"0.0.0-other".parse::<VarLenUnicode>().unwrap())
            .unwrap();
    }
    let err = refused(&dir, &["resume", "version.h5"]);
    assert!(
        err.contains("version.h5") && err.contains("0.0.0-other"),
        "{err}"
    );

    // another scenario's run does not continue or overwrite it
    std::fs::write(dir.join("other.toml"), SCENARIO.replace("9090", "9091")).unwrap();
    let mut other = CHECKPOINTED;
    other[1] = "other.toml";
    let err = refused(&dir, &other);
    assert!(
        err.contains("ck.h5") && err.contains("another scenario"),
        "{err}"
    );
    assert_eq!(std::fs::read(dir.join("ck.h5")).unwrap(), good);

    // the run itself, repeated, continues the checkpoint (a requeued job); here: resume
    let reached = resume_and_compare(&dir, "ck.h5", "out.h5");
    assert!(
        reached >= 2,
        "the first checkpoint is at 0.25 Gyr: {reached}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// SIGTERM and SIGINT with no periodic checkpoint due before the end (X = 10 Gyr > the run):
/// the checkpoint exists only because the signal wrote it, part-way through the only epoch; the
/// process ends with that signal; the resumed run equals the uninterrupted one.
#[test]
fn sigterm_and_sigint_write_a_final_checkpoint_and_end_with_the_signal() {
    for (signal, name) in [(libc::SIGTERM, "SIGTERM"), (libc::SIGINT, "SIGINT")] {
        let dir = tmpdir(name);
        let mut args = CHECKPOINTED;
        args[10] = "10";
        let mut child = spawn(&dir, &args);
        let mut stderr = BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        stderr.read_line(&mut line).unwrap();
        assert!(line.contains("checkpointed run:"), "{line}");
        std::thread::sleep(Duration::from_millis(150));
        assert!(
            !dir.join("ck.h5").exists(),
            "no periodic checkpoint before the end"
        );
        // SAFETY: kill only sends a signal to our child.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
        let status = child.wait().unwrap();
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
        assert_eq!(status.signal(), Some(signal), "{status}: {rest}");
        assert!(
            rest.contains(&format!(
                "interrupted by {name}: checkpoint written to ck.h5"
            )),
            "{rest}"
        );
        assert!(!dir.join("out.h5").exists());
        let reached = resume_and_compare(&dir, "ck.h5", "out.h5");
        assert_eq!(reached, 0, "every star still in the first (only) epoch");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn unwritable_and_vanishing_paths_stop_the_run_naming_the_file() {
    let dir = tmpdir("faults");
    // refused before any computation: a missing directory, a parent that is a file, an
    // existing file that is not a checkpoint (never overwritten), the --out file
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    for (path, says) in [
        ("missing/ck.h5", "missing/ck.h5"),
        ("s.toml/ck.h5", "s.toml/ck.h5"),
        (
            "notes.txt",
            "notes.txt: the file exists and is not a checkpoint",
        ),
        ("out.h5", "it is the --out file"),
    ] {
        let mut args = CHECKPOINTED;
        args[8] = path;
        let err = refused(&dir, &args);
        assert!(err.contains(says), "{path}: {err}");
    }
    assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"mine");

    // the checkpoint's directory removed during the run: the next save fails by name
    std::fs::create_dir(dir.join("sub")).unwrap();
    let mut args = CHECKPOINTED;
    args[8] = "sub/ck.h5";
    let mut child = spawn(&dir, &args);
    wait_for(&dir.join("sub/ck.h5"), &mut child);
    std::fs::remove_dir_all(dir.join("sub")).unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("sub/ck.h5") && err.contains("was not saved"),
        "{err}"
    );

    // --out's directory removed during the run: the outputs fail by name, the complete
    // checkpoint stays, and resuming writes the outputs without recomputing
    std::fs::create_dir(dir.join("o")).unwrap();
    let mut args = CHECKPOINTED;
    args[5] = "o/out.h5";
    let mut child = spawn(&dir, &args);
    wait_for(&dir.join("ck.h5"), &mut child);
    std::fs::remove_dir_all(dir.join("o")).unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("o/out.h5") && err.contains("the run is complete in the checkpoint ck.h5"),
        "{err}"
    );
    std::fs::create_dir(dir.join("o")).unwrap();
    let (json, stderr) = ok(&dir, &["resume", "ck.h5", "--threads", "2"]);
    assert!(
        stderr.contains(&format!("({TIMES} of {TIMES} output times)")),
        "{stderr}"
    );
    let (json_ref, contents_ref) = uninterrupted();
    assert_eq!(&json_without_command(&json), json_ref);
    assert_eq!(&contents(&dir.join("o/out.h5")), contents_ref);
    assert!(!dir.join("ck.h5").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A full disk: the checkpoint on a 4 MB tmpfs mounted in a private mount
/// namespace (`unshare -rm`, so nothing outside the test's shell sees it, and it vanishes with
/// the shell; skipped with a message where the machine allows no such mount). The up-front
/// check passes (one checkpoint of ~2.5 MB fits) and so does the first save, but the second,
/// written beside the first before the rename, does not fit: the run stops naming the file and
/// "no space left on device", no temporary file is left, and the first checkpoint is whole (it
/// resumes to the uninterrupted run's bits).
#[test]
fn a_full_disk_stops_the_run_and_keeps_the_last_checkpoint() {
    let dir = tmpdir("full");
    std::fs::create_dir(dir.join("small")).unwrap();
    let script = r#"mount -t tmpfs -o size=4m tmpfs small || exit 99
"$0" run s.toml --threads 2 --out out.h5 --json --checkpoint small/ck.h5 --checkpoint-every-gyr 0.25 > /dev/null 2> err.txt
status=$?
"$0" resume small/ck.h5 > /dev/null 2> err2.txt
ls -A small > listing.txt
cp small/ck.h5 ck.h5
exit $status"#;
    let status = {
        let _guard = spawning();
        Command::new("unshare")
            .current_dir(&dir)
            .args(["-rm", "sh", "-c", script, env!("CARGO_BIN_EXE_erasure")])
            .stderr(Stdio::null())
            .status()
    };
    let status = match status {
        Ok(s) if s.code() != Some(99) && dir.join("err.txt").exists() => s,
        other => {
            eprintln!("skipped: cannot mount a small tmpfs here (unshare -rm, mount): {other:?}");
            std::fs::remove_dir_all(&dir).unwrap();
            return;
        }
    };
    let err = std::fs::read_to_string(dir.join("err.txt")).unwrap();
    assert!(!status.success(), "{err}");
    // a resume on the disk the run filled asks for what it writes: one whole new checkpoint
    // beside the old (its last, at most the old one plus the JSON of the times still to come),
    // not a multiple of it
    let resumed = std::fs::read_to_string(dir.join("err2.txt")).unwrap();
    let size = std::fs::metadata(dir.join("ck.h5")).unwrap().len() as f64;
    let needed: f64 = resumed
        .split_once("the file needs about ")
        .and_then(|(_, tail)| tail.split_once(" MB"))
        .and_then(|(mb, _)| mb.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no size in MB in: {resumed}"))
        * 1e6;
    assert!(
        resumed.contains("every save writes a whole new checkpoint"),
        "{resumed}"
    );
    assert!(
        needed > 0.95 * size && needed < 1.25 * size,
        "a resume of a {size} B checkpoint asks for {needed} B: {resumed}"
    );
    assert!(
        err.contains("small/ck.h5") && err.contains("no space left on device"),
        "{err}"
    );
    assert!(
        err.contains("(2 of 16 output times)"),
        "one save fitted: {err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("listing.txt")).unwrap(),
        "ck.h5\n",
        "no temporary file left on the full disk"
    );
    assert!(!dir.join("out.h5").exists());
    assert_eq!(resume_and_compare(&dir, "ck.h5", "out.h5"), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two processes continuing one checkpoint: the second (a resume, or the run's own command
/// line requeued) is refused at once, naming the first's PID, while the first holds the lock;
/// the first, a `resume --json` of a run started without --json, prints the JSON of the
/// uninterrupted `run --json` and writes the same file, and leaves neither the checkpoint nor
/// its lock file.
#[test]
fn a_second_process_on_one_checkpoint_is_refused_at_once_and_resume_prints_the_runs_json() {
    let dir = tmpdir("lock");
    let args: Vec<&str> = CHECKPOINTED
        .into_iter()
        .filter(|a| *a != "--json")
        .collect();
    let mut child = spawn(&dir, &args);
    wait_for(&dir.join("ck.h5"), &mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    let mut first = {
        let _guard = spawning();
        Command::new(env!("CARGO_BIN_EXE_erasure"))
            .current_dir(&dir)
            .args(["resume", "ck.h5", "--threads", "2", "--json"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut stderr = BufReader::new(first.stderr.take().unwrap());
    let mut line = String::new();
    // the lock is taken before the checkpoint is read, so before this first notice
    stderr.read_line(&mut line).unwrap();
    assert!(line.contains("checkpointed run:"), "{line}");
    // held still, so that it certainly holds the lock while the others try
    // SAFETY: kill only sends a signal to our child.
    assert_eq!(unsafe { libc::kill(first.id() as i32, libc::SIGSTOP) }, 0);
    for other in [&["resume", "ck.h5", "--threads", "2"][..], &args] {
        let started = Instant::now();
        let err = refused(&dir, other);
        assert!(
            err.contains("another erasure process")
                && err.contains(&format!("(PID {})", first.id())),
            "{other:?}: {err}"
        );
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{other:?} computed"
        );
    }
    // SAFETY: as above.
    assert_eq!(unsafe { libc::kill(first.id() as i32, libc::SIGCONT) }, 0);
    let out = first.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (json_ref, contents_ref) = uninterrupted();
    let json = String::from_utf8(out.stdout).unwrap();
    assert_eq!(&json_without_command(&json), json_ref, "resume --json");
    assert_eq!(&contents(&dir.join("out.h5")), contents_ref);
    assert!(!dir.join("ck.h5").exists() && !dir.join(".ck.h5.erasure-lock").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
