//! `erasure orbits --checkpoint FILE --checkpoint-every-stars N` and `erasure resume FILE`
//! (`drive::orbits`): a run stopped by SIGTERM after its first save, then resumed, prints the
//! JSON and writes the HDF5 file of one uninterrupted run bit for bit (provenance's command line
//! aside), and the checkpoint is removed. Six stars over 0.5 Gyr at ten times the fiducial
//! density on one thread: about 0.2 s of CPU a star, so the signal arrives mid-run.

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;
use common::{contents, erasure, json_without_command, spawning};

const SCENARIO: &str = r#"
seed = 4242
[subhaloes]
density_scale = 10.0
[ensemble]
duration_gyr = 0.5
output_interval_myr = 125
[orbits]
stars = 6
"#;

fn ok(dir: &Path, args: &[&str]) -> (String, String) {
    let out = erasure(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "erasure {args:?} failed: {stderr}");
    (String::from_utf8(out.stdout).unwrap(), stderr)
}

#[test]
fn sigterm_then_resume_equals_an_uninterrupted_orbit_ensemble_bit_for_bit() {
    let dir = common::tmpdir("orbit-ckpt", "sigterm", SCENARIO);
    let (reference, _) = ok(
        &dir,
        &[
            "orbits",
            "s.toml",
            "--threads",
            "2",
            "--out",
            "full.h5",
            "--json",
        ],
    );
    let child = {
        let _guard = spawning();
        Command::new(env!("CARGO_BIN_EXE_erasure"))
            .current_dir(&dir)
            .args([
                "orbits",
                "s.toml",
                "--threads",
                "1",
                "--out",
                "out.h5",
                "--json",
                "--checkpoint",
                "ck.h5",
                "--checkpoint-every-stars",
                "1",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut child = child;
    let start = Instant::now();
    while !dir.join("ck.h5").exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended before saving");
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: kill only sends a signal to our child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(libc::SIGTERM), "{status}");
    assert!(!dir.join("out.h5").exists(), "stopped before the end");

    let (json, stderr) = ok(&dir, &["resume", "ck.h5", "--threads", "2"]);
    let done: u64 = stderr
        .split_once("continuing ck.h5: ")
        .and_then(|(_, tail)| tail.split_whitespace().next())
        .and_then(|k| k.parse().ok())
        .unwrap_or_else(|| panic!("no resume notice in: {stderr}"));
    assert!((1..6).contains(&done), "resumed mid-run: {stderr}");
    assert_eq!(
        json_without_command(&json),
        json_without_command(&reference),
        "the JSON differs"
    );
    let (got, want) = (
        contents(&dir.join("out.h5")),
        contents(&dir.join("full.h5")),
    );
    assert_eq!(got.len(), want.len());
    for (a, b) in got.iter().zip(&want) {
        if a.0 != "command" {
            assert_eq!(a, b, "out.h5 differs from the uninterrupted run");
        }
    }
    assert!(!dir.join("ck.h5").exists(), "the checkpoint is removed");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_orbit_checkpoint_never_replaces_a_run_checkpoint() {
    let dir = common::tmpdir("orbit-ckpt", "other", SCENARIO);
    let run_ck = dir.join("run.h5");
    {
        let _guard = common::opening_in_process();
        let file = hdf5::File::create(&run_ck).unwrap();
        let kind: hdf5::types::VarLenUnicode = "erasure run checkpoint".parse().unwrap();
        file.new_attr::<hdf5::types::VarLenUnicode>()
            .create("kind")
            .unwrap()
            .write_scalar(&kind)
            .unwrap();
    }
    let before = std::fs::read(&run_ck).unwrap();
    let out = erasure(
        &dir,
        &["orbits", "s.toml", "--checkpoint", "run.h5", "--force"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "replaced a run checkpoint: {stderr}");
    assert!(stderr.contains("run.h5"), "{stderr}");
    assert_eq!(std::fs::read(&run_ck).unwrap(), before, "left as it was");
    std::fs::remove_dir_all(&dir).unwrap();
}
