//! HDF5 plumbing shared by every writer: text attributes, datasets with a `units` attribute,
//! the provenance every file carries, and atomic creation.
//!
//! Atomic creation: the file is written under a temporary name in the target's directory
//! (`.NAME.tmp-PID`) and renamed into place only once it is complete and closed; on any failure
//! the temporary file is removed, so neither a partial file under the requested name nor a
//! stray temporary one is left behind.

use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

/// Why an HDF5 file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Hdf5WriteError {
    #[error("{path}: the HDF5 library failed to write the file")]
    Hdf5 { path: String, source: hdf5::Error },
    #[error("{path}: cannot create the file here")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a file name (a directory, or no name)")]
    BadPath { path: String },
}

/// A variable-length UTF-8 string (what h5py writes and reads by default).
pub fn text(s: &str) -> VarLenUnicode {
    // VarLenUnicode refuses only interior NUL bytes, which no string of ours should contain.
    s.replace('\0', " ")
        .parse()
        .expect("a string without NUL is valid VarLenUnicode")
}

/// A scalar string attribute `name` = `value` on a file, group or dataset.
pub fn write_text_attr(location: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    location
        .new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&text(value))
}

/// A dataset of `shape` (row-major `data`) with its `units` attribute and, if given, a
/// `description` attribute.
pub fn write_dataset<T: hdf5::H5Type>(
    group: &hdf5::Group,
    name: &str,
    shape: &[usize],
    data: &[T],
    units: &str,
    description: Option<&str>,
) -> hdf5::Result<()> {
    let ds = group
        .new_dataset::<T>()
        .shape(shape.to_vec())
        .create(name)?;
    ds.write_raw(data)?;
    write_text_attr(&ds, "units", units)?;
    if let Some(description) = description {
        write_text_attr(&ds, "description", description)?;
    }
    Ok(())
}

/// The provenance every output file carries as root attributes: `seed` (u64), `scenario` (the
/// resolved TOML, every key with its value), `version` and `git_commit` of the program, and
/// `command` (this process's command line, `Provenance::new`).
pub fn write_provenance(file: &hdf5::File, seed: u64, scenario_toml: &str) -> hdf5::Result<()> {
    write_provenance_record(
        file,
        &crate::provenance::Provenance::new(seed, scenario_toml.to_string()),
    )
}

/// `provenance` as root attributes: `command`, `version`, `git_commit`, `seed` (u64) and
/// `scenario` (the resolved TOML), the same record as the `"provenance"` of every `--json`.
pub fn write_provenance_record(
    file: &hdf5::File,
    provenance: &crate::provenance::Provenance,
) -> hdf5::Result<()> {
    let p = provenance;
    write_text_attr(file, "command", &p.command)?;
    write_text_attr(file, "version", p.version)?;
    write_text_attr(file, "git_commit", p.git_commit)?;
    file.new_attr::<u64>()
        .create("seed")?
        .write_scalar(&p.seed)?;
    write_text_attr(file, "scenario", &p.scenario_toml)
}

fn temporary_path(path: &Path) -> Result<PathBuf, Hdf5WriteError> {
    let name = path.file_name().ok_or_else(|| Hdf5WriteError::BadPath {
        path: path.display().to_string(),
    })?;
    Ok(path.with_file_name(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Check before a long computation that a file can be created beside `path` (creates and
/// removes the temporary file), so a bad output path fails in a second rather than at the end.
pub fn check_writable(path: &Path) -> Result<(), Hdf5WriteError> {
    let shown = path.display().to_string();
    if path.is_dir() {
        return Err(Hdf5WriteError::BadPath { path: shown });
    }
    let tmp = temporary_path(path)?;
    let io = |source| Hdf5WriteError::Io {
        path: shown.clone(),
        source,
    };
    std::fs::File::create(&tmp).map_err(io)?;
    std::fs::remove_file(&tmp).map_err(io)
}

/// Create `path` atomically: `fill` writes the contents into a temporary file, which is closed
/// and renamed into place; on failure it is removed and nothing appears under `path`.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), Hdf5WriteError> {
    let shown = path.display().to_string();
    let tmp = temporary_path(path)?;
    let result = (|| {
        let file = hdf5::File::create(&tmp)?;
        fill(&file)?;
        file.close()
    })();
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Hdf5WriteError::Hdf5 {
            path: shown,
            source,
        });
    }
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Hdf5WriteError::Io {
            path: shown,
            source,
        }
    })
}
