//! What the tests that run the `erasure` binary and compare its HDF5 files bit for bit share
//! (cli/tests/cli/job_arrays.rs, scan.rs, checkpoints.rs, mpi.rs): the fork guard, a scratch directory
//! with a scenario, the child process, and the files' contents as exact bits.
//!
//! Each test file uses only part of this module, hence the `dead_code` allowance.
#![allow(dead_code)]

use hdf5::types::{IntSize, TypeDescriptor, VarLenUnicode};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// HDF5 opens files without close-on-exec and locks them with `flock`. A child `erasure`
/// spawned by another test thread while this process holds a file open read-write inherits the
/// descriptor, and with it the lock, for its whole life: a later command that opens the file
/// then fails with "unable to lock file" (seen once in CI). So spawning a child (shared) and
/// opening a file in this process (exclusive) never overlap.
static FORK_GUARD: RwLock<()> = RwLock::new(());

/// Hold while a child process starts and runs.
pub fn spawning() -> RwLockReadGuard<'static, ()> {
    FORK_GUARD.read().unwrap_or_else(|e| e.into_inner())
}

/// Hold while this process has an HDF5 file open.
pub fn opening_in_process() -> RwLockWriteGuard<'static, ()> {
    FORK_GUARD.write().unwrap_or_else(|e| e.into_inner())
}

/// A fresh directory `erasure-PREFIX-NAME-PID` under the system's temporary directory, holding
/// `s.toml` = `scenario`.
pub fn tmpdir(prefix: &str, name: &str, scenario: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("erasure-{prefix}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("s.toml"), scenario).unwrap();
    d
}

/// `erasure ARGS` run in `dir`, under the fork guard.
pub fn erasure(dir: &Path, args: &[&str]) -> Output {
    let _guard = spawning();
    Command::new(env!("CARGO_BIN_EXE_erasure"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the erasure binary runs")
}

/// The stdout of a command that must succeed.
pub fn ok(dir: &Path, args: &[&str]) -> String {
    let out = erasure(dir, args);
    assert!(
        out.status.success(),
        "erasure {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The stderr of a command that must fail.
pub fn refused(dir: &Path, args: &[&str]) -> String {
    let out = erasure(dir, args);
    assert!(!out.status.success(), "erasure {args:?} should have failed");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A text attribute.
pub fn text_attr(location: &hdf5::Location, name: &str) -> String {
    let a: VarLenUnicode = location.attr(name).unwrap().read_scalar().unwrap();
    a.to_string()
}

/// A dataset as its shape and exact bits, with its units where it has them: equal strings iff
/// equal contents.
pub fn dataset_bits(ds: &hdf5::Dataset) -> String {
    let value = value_text(ds);
    match ds.attr("units") {
        Ok(a) => format!("{value} [{}]", a.read_scalar::<VarLenUnicode>().unwrap()),
        Err(_) => value,
    }
}

/// An HDF5 dataset's or attribute's value as exact bits, with its shape (and for integers and
/// strings, their type): two equal texts iff equal values.
fn value_text(c: &hdf5::Container) -> String {
    let shape = c.shape();
    match c.dtype().unwrap().to_descriptor().unwrap() {
        TypeDescriptor::Float(_) => format!(
            "{shape:?} {:x?}",
            c.read_raw::<f64>()
                .unwrap()
                .iter()
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        ),
        TypeDescriptor::Unsigned(IntSize::U1) => {
            format!("{shape:?} u8 {:?}", c.read_raw::<u8>().unwrap())
        }
        TypeDescriptor::Unsigned(_) => format!("{shape:?} u {:?}", c.read_raw::<u64>().unwrap()),
        TypeDescriptor::Integer(_) => format!("{shape:?} i {:?}", c.read_raw::<i64>().unwrap()),
        TypeDescriptor::VarLenUnicode => format!(
            "{shape:?} s {:?}",
            c.read_raw::<VarLenUnicode>()
                .unwrap()
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
        ),
        other => panic!("unexpected type {other:?}"),
    }
}

/// Every attribute of `location` as (`path@name`, value), a `command` attribute left out.
fn attributes(location: &hdf5::Location, path: &str, out: &mut Vec<(String, String)>) {
    for name in location.attr_names().unwrap() {
        if name == "command" {
            continue;
        }
        out.push((
            format!("{path}@{name}"),
            value_text(&location.attr(&name).unwrap()),
        ));
    }
}

/// `group`'s attributes, datasets (with theirs) and subgroups, recursively.
fn walk(group: &hdf5::Group, out: &mut Vec<(String, String)>) {
    attributes(group, &group.name(), out);
    for ds in group.datasets().unwrap() {
        attributes(&ds, &ds.name(), out);
        out.push((ds.name(), value_text(&ds)));
    }
    for sub in group.groups().unwrap() {
        walk(&sub, out);
    }
}

/// Every attribute and dataset of an HDF5 file, in every group, as exact bits (`command`
/// attributes left out), sorted: two files give equal lists iff their contents agree bit for
/// bit. A run file, a merged part, a resumed run and a scan file (a group per point) alike.
pub fn contents(path: &Path) -> Vec<(String, String)> {
    let _guard = opening_in_process();
    let file = hdf5::File::open(path).unwrap();
    let mut out = Vec::new();
    walk(&file, &mut out);
    out.sort();
    out
}

/// The JSON without provenance's command line (the one line two equal runs may differ in).
pub fn json_without_command(text: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
    let provenance = v["provenance"]
        .as_object_mut()
        .expect("a provenance object");
    assert!(provenance.remove("command").is_some());
    v
}
