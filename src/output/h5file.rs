//! HDF5 plumbing shared by every writer: text attributes, datasets with a `units` attribute,
//! the provenance every file carries, and a safe, atomic creation of the file.
//!
//! # What a write may and may not do
//! - **Refused targets.** An output path that is, or resolves to (same device and inode), a
//!   scenario file this process read ([`crate::scenario::loaded_files`]); a directory, a device,
//!   a FIFO or a socket; an existing file with no write bit; a name the directory cannot hold.
//!   [`check_output`] refuses these before the computation, and [`write_atomically`] checks
//!   again just before writing.
//! - **Existing files** follow the one overwrite policy (`output::overwrite`): refused unless
//!   the command was given `--force`, and a checkpoint, part or scenario file never replaced by
//!   another kind of output.
//! - **Symlinks are written through** (with `--force`, as the target exists): an output path
//!   that is a symlink to an existing file replaces the file it points to (the link is kept and
//!   still points to it, now holding the new contents). A dangling symlink, a symlink loop and
//!   a symlink to a FIFO, device or socket (`/dev/stdout` on a pipe) are refused, each by its
//!   name. The checks above apply to the target.
//! - **An existing file keeps its permission bits** (the new file gets them before the rename).
//!   The new file is a new inode: other hard links to the old file keep the old contents (a
//!   notice on stderr says so when the old file has more than one link).
//! - **Free space and the file-size limit** are checked up front against an estimate of the
//!   file's size ([`estimated_size`]), after a file has been created and removed beside the
//!   target (so a read-only file system or a missing permission is named by its errno, not
//!   taken for a full disk): statvfs's space available to us in the target's directory must
//!   exceed it (a pseudo file system such as sysfs, which has no blocks, is not "full"), and so
//!   must RLIMIT_FSIZE (`ulimit -f`). A write that still runs out of space says "no space left
//!   on device" plainly, and one that passes the file-size limit names the limit (SIGXFSZ is
//!   ignored by `main`, so the write fails with EFBIG instead of the signal ending the process
//!   silently with its temporary file left behind), rather than handing on the HDF5 library's
//!   error stack.
//! - **Atomic creation**: the file is written under a temporary name in the target's
//!   directory and renamed into place only once complete and closed, so the target is either
//!   its old self or the whole new file. The temporary file is removed on every exit path the
//!   process controls: a failed write, a panic (a drop guard), and SIGINT, SIGTERM or SIGHUP
//!   during the write (a `signal-hook` thread removes the registered temporary files, then
//!   re-raises the signal with its default action, so the exit status still says which signal
//!   ended the process). Only SIGKILL (or a power cut) can leave one behind. A long computation
//!   may take the first of those signals for itself ([`defer_termination_signals`]: a
//!   checkpointed run stops at a safe point and saves); a second one still ends the process.
//! - **Temporary names** are `.NAME.erasure-tmp-PID` beside the target. When that would exceed
//!   the 255-byte name limit, NAME is cut to fit and followed by `~` and 16 hexadecimal digits
//!   of a hash (64-bit FNV-1a) of the whole name, so any name the directory can hold can be
//!   written. A later [`check_output`] of the same target reports, on stderr, every temporary
//!   file of that name whose PID is no longer running (a write that was killed). It does not
//!   delete them: a file of that name is very probably ours, but not certainly, and deleting a
//!   file the user did not name is not ours to decide; the message gives the command to remove it.

use crate::output::temporary::{Temporary, remove_own_stale, temporary_path};
use hdf5::types::VarLenUnicode;
use std::io::ErrorKind;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

pub use crate::output::temporary::{
    defer_termination_signals, pending_signal, remove_temporaries_without_allocating,
    stale_temporaries,
};

pub use crate::output::overwrite::OutputKind;

/// Why an HDF5 file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Hdf5WriteError {
    #[error("{path}: the HDF5 library failed to write the file")]
    Hdf5 { path: String, source: hdf5::Error },
    #[error("{path}: cannot {action}")]
    Io {
        path: String,
        action: &'static str,
        source: std::io::Error,
    },
    #[error("{path}: not a file name (a directory, or no name)")]
    BadPath { path: String },
    #[error("{path}: refusing to write the output here: {reason}")]
    Refused { path: String, reason: String },
    #[error(
        "{path}: the file is larger than this process may write (the file-size limit, ulimit -f / RLIMIT_FSIZE, is {limit}{needed}); nothing was written under {path}: raise the limit (`ulimit -f unlimited`) or write elsewhere"
    )]
    TooLarge {
        path: String,
        /// Human-readable limit ("10.2 kB").
        limit: String,
        /// ", the file needs about 1.2 MB" when estimated, else empty.
        needed: String,
    },
    #[error(
        "{path}: no space left on device ({available} available in {directory}{needed}); nothing was written under {path}"
    )]
    NoSpace {
        path: String,
        directory: String,
        /// Human-readable sizes ("1.2 MB").
        available: String,
        /// ", the file needs about 1.2 MB" when estimated, else empty.
        needed: String,
    },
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

/// The 8-byte signature an HDF5 file starts with (when it has no user block, as erasure's).
const HDF5_SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";

/// Does the file at `path` start with the HDF5 signature? (false if it cannot be read)
pub fn starts_as_hdf5(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| &head == HDF5_SIGNATURE)
}

/// Why [`open_to_read`] could not open a file.
#[derive(Debug)]
pub enum ReadFailure {
    /// Missing, not a regular file, or not HDF5: the whole one-line message, naming the file
    /// ("FILE: no such file", "FILE: not an HDF5 file (...)").
    Unopenable(String),
    /// An HDF5 file the library cannot open (truncated, damaged): the reason in words.
    Damaged(String),
}

/// Open an HDF5 file this program wrote, for reading back (a job-array part, a checkpoint).
/// The reasons are one line each: the HDF5 library's own printing of its error stack is
/// silenced (the hdf5 crate does so when it initialises the library; said again here so that
/// no stack dump can reach stderr) and only the first line of its error is kept.
pub fn open_to_read(path: &Path) -> Result<hdf5::File, ReadFailure> {
    hdf5::silence_errors(true);
    let shown = path.display();
    let unopenable = |why: String| ReadFailure::Unopenable(format!("{shown}: {why}"));
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        ErrorKind::NotFound => unopenable("no such file".into()),
        _ => unopenable(format!("cannot read it: {e}")),
    })?;
    if meta.is_dir() {
        return Err(unopenable("a directory, not an HDF5 file".into()));
    }
    if !meta.is_file() {
        return Err(unopenable(
            "not a regular file (a FIFO, a device or a socket)".into(),
        ));
    }
    if !starts_as_hdf5(path) {
        let what = if meta.len() < 8 {
            format!("{} bytes long, too short for one", meta.len())
        } else {
            "it does not start with the HDF5 signature".to_string()
        };
        return Err(unopenable(format!("not an HDF5 file ({what})")));
    }
    hdf5::File::open(path).map_err(|e| {
        let text = e.to_string();
        let first = text.lines().next().unwrap_or("").trim();
        ReadFailure::Damaged(format!(
            "HDF5 cannot open it (truncated or damaged?): {first}"
        ))
    })
}

/// A text attribute of `file`'s root; the reason in words when it is missing.
pub fn read_text_attr(file: &hdf5::File, name: &str) -> Result<String, String> {
    file.attr(name)
        .and_then(|a| a.read_scalar::<VarLenUnicode>())
        .map(|v| v.as_str().to_string())
        .map_err(|_| format!("no text attribute `{name}`"))
}

/// An unsigned integer attribute of `file`'s root; the reason in words when it is missing.
pub fn read_u64_attr(file: &hdf5::File, name: &str) -> Result<u64, String> {
    file.attr(name)
        .and_then(|a| a.read_scalar::<u64>())
        .map_err(|_| format!("no integer attribute `{name}`"))
}

/// A floating-point attribute of `file`'s root; the reason in words when it is missing.
pub fn read_f64_attr(file: &hdf5::File, name: &str) -> Result<f64, String> {
    file.attr(name)
        .and_then(|a| a.read_scalar::<f64>())
        .map_err(|_| format!("no floating-point attribute `{name}`"))
}

/// A dataset of `shape` (row-major `data`; an empty `shape` is a scalar holding `data[0]`) with
/// its `units` and `description` attributes: the layout convention of every HDF5 file erasure
/// writes (run files, flyby and kick-response files, job-array parts), all written through here.
/// `units` is "1" for a dimensionless number; neither may be empty.
pub fn write_dataset<T: hdf5::H5Type>(
    group: &hdf5::Group,
    name: &str,
    shape: &[usize],
    data: &[T],
    units: &str,
    description: &str,
) -> hdf5::Result<()> {
    assert!(
        !units.is_empty() && !description.is_empty(),
        "dataset {name}: every dataset carries non-empty units and description"
    );
    let ds = group
        .new_dataset::<T>()
        .shape(shape.to_vec())
        .create(name)?;
    ds.write_raw(data)?;
    write_text_attr(&ds, "units", units)?;
    write_text_attr(&ds, "description", description)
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

/// An estimate of an HDF5 file's size, bytes: `values` 8-byte numbers in `datasets` datasets
/// plus `text_bytes` of string attributes. HDF5 1.10 with contiguous datasets spends about
/// 0.6 kB per dataset on its object header and `units` attribute, and a few kB on the
/// superblock and root group; the estimate takes 1 kB and 4 kB (measured: a 2-star
/// `erasure run` file of 17.8 kB is estimated at 36 kB). It only has to be a safe figure for
/// the free-space check, which it makes a little stricter than needed.
pub fn estimated_size(values: u64, datasets: u64, text_bytes: u64) -> u64 {
    4096 + 1024 * datasets + 8 * values + 2 * text_bytes
}

pub use crate::scenario::limits::human_bytes;

// ---- the target ----------------------------------------------------------------------------

/// Where the file will really go: `path`, or the file a symlink points to.
struct Target {
    /// As the user wrote it (for messages).
    shown: String,
    /// The file to replace or create (symlinks resolved).
    file: PathBuf,
    /// Its metadata when it exists.
    existing: Option<std::fs::Metadata>,
}

impl Target {
    fn directory(&self) -> PathBuf {
        match self.file.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }
}

/// What a file that is not a regular file is, for messages (None: a regular file).
fn special_kind(kind: std::fs::FileType) -> Option<&'static str> {
    if kind.is_dir() {
        Some("a directory")
    } else if kind.is_block_device() || kind.is_char_device() {
        Some("a device")
    } else if kind.is_fifo() {
        Some("a FIFO (named pipe)")
    } else if kind.is_socket() {
        Some("a socket")
    } else if !kind.is_file() {
        Some("not a regular file")
    } else {
        None
    }
}

/// Follow the symlink `path` to the file it names: (that file, its metadata), or why not in
/// words. A loop, a missing target and a link that cannot be followed are told apart, and a
/// link to a FIFO, a device or a socket (`/dev/stdout` to a pipe: a /proc magic link whose
/// target has no path) is named as what it reaches.
fn follow_link(path: &Path) -> Result<(PathBuf, std::fs::Metadata), String> {
    let points_to = std::fs::read_link(path)
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| "?".into());
    let meta = match std::fs::metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
            return Err(format!(
                "it is a symlink loop ({points_to} leads back to itself after too many links)"
            ));
        }
        Err(e) if e.kind() == ErrorKind::NotFound => {
            return Err(format!(
                "it is a symlink to a missing file ({points_to}); erasure writes through \
                 symlinks only to existing files"
            ));
        }
        Err(e) => {
            return Err(format!(
                "it is a symlink ({points_to}) that cannot be followed: {e}"
            ));
        }
    };
    if let Some(what) = special_kind(meta.file_type()) {
        return Err(format!(
            "it is a symlink ({points_to}) to {what}; the output must be a regular file (new or \
             to be replaced)"
        ));
    }
    std::fs::canonicalize(path)
        .map(|resolved| (resolved, meta))
        .map_err(|e| format!("it is a symlink ({points_to}) whose target has no path: {e}"))
}

/// Resolve and vet the target for an output of `kind` (every refusal of the module docs and
/// of `output::overwrite` except free space).
fn vet_target(path: &Path, kind: OutputKind) -> Result<Target, Hdf5WriteError> {
    let shown = path.display().to_string();
    let refuse = |reason: String| Hdf5WriteError::Refused {
        path: shown.clone(),
        reason,
    };
    if path.file_name().is_none() || path.as_os_str().as_bytes().ends_with(b"/") {
        return Err(Hdf5WriteError::BadPath { path: shown });
    }
    let (file, existing) = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == ErrorKind::NotFound => (path.to_path_buf(), None),
        Err(source) => {
            return Err(Hdf5WriteError::Io {
                path: shown,
                action: "look at the output path",
                source,
            });
        }
        Ok(meta) if meta.file_type().is_symlink() => {
            let (resolved, meta) = follow_link(path).map_err(refuse)?;
            (resolved, Some(meta))
        }
        Ok(meta) => (path.to_path_buf(), Some(meta)),
    };
    if let Some(meta) = &existing {
        if let Some(what) = special_kind(meta.file_type()) {
            return Err(refuse(format!(
                "it is {what}; the output must be a regular file (new or to be replaced)"
            )));
        }
        if let Some(input) = crate::scenario::loaded_files()
            .iter()
            .find(|f| f.device == meta.dev() && f.inode == meta.ino())
        {
            return Err(refuse(format!(
                "it is the scenario file this command read ({}); choose another output name",
                input.path.display()
            )));
        }
        if let Some(reason) = crate::output::overwrite::refusal(&file, kind) {
            return Err(refuse(reason));
        }
        if meta.permissions().mode() & 0o222 == 0 {
            return Err(refuse(
                "the existing file is read-only (no write permission bit); remove it or make it \
                 writable to replace it"
                    .into(),
            ));
        }
    }
    let target = Target {
        shown: shown.clone(),
        file,
        existing,
    };
    let dir = target.directory();
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => Ok(target),
        Ok(_) => Err(refuse(format!("{} is not a directory", dir.display()))),
        Err(source) => Err(Hdf5WriteError::Io {
            path: target.shown,
            action: "find the output's directory",
            source,
        }),
    }
}

/// Bytes available to this process in the file system holding `dir` (statvfs f_bavail x
/// f_frsize), or None if statvfs fails or the file system has no blocks at all (sysfs, procfs:
/// pseudo file systems report 0 of 0, which is not "full"; what they refuse is said by the
/// errno of creating a file there).
fn available_bytes(dir: &Path) -> Option<u64> {
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a NUL-terminated path and `s` a valid, writable statvfs.
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 || s.f_blocks == 0 {
        return None;
    }
    Some((s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
}

/// The largest file this process may write (RLIMIT_FSIZE, `ulimit -f`), bytes; None if
/// unlimited. A write past it fails with EFBIG (SIGXFSZ is ignored, `main`), so a file
/// expected to be larger is refused before the computation.
pub fn file_size_limit() -> Option<u64> {
    crate::scenario::limits::soft_rlimit(libc::RLIMIT_FSIZE)
}

/// EFBIG for `target`: the file-size limit is in the way; `needed` the estimated size.
fn too_large(target: &Target, needed: Option<u64>) -> Hdf5WriteError {
    Hdf5WriteError::TooLarge {
        path: target.shown.clone(),
        limit: file_size_limit().map_or("?".into(), human_bytes),
        needed: needed.map_or(String::new(), |n| {
            format!(", the file needs about {}", human_bytes(n))
        }),
    }
}

/// An io error of writing `target`, ENOSPC and EFBIG said plainly.
fn write_error(
    target: &Target,
    needed: Option<u64>,
    action: &'static str,
    source: std::io::Error,
) -> Hdf5WriteError {
    match source.raw_os_error() {
        Some(libc::ENOSPC) => no_space(target, needed),
        Some(libc::EFBIG) => too_large(target, needed),
        _ => Hdf5WriteError::Io {
            path: target.shown.clone(),
            action,
            source,
        },
    }
}

/// ENOSPC for `target`; `needed` the estimated size, bytes, when known.
fn no_space(target: &Target, needed: Option<u64>) -> Hdf5WriteError {
    let dir = target.directory();
    Hdf5WriteError::NoSpace {
        path: target.shown.clone(),
        directory: dir.display().to_string(),
        available: available_bytes(&dir).map_or("?".into(), human_bytes),
        needed: needed.map_or(String::new(), |n| {
            format!(", the file needs about {}", human_bytes(n))
        }),
    }
}

/// Check, before a long computation, that `path` can receive an output file of about
/// `estimated_bytes` (0: unknown): every refusal of the module docs and the overwrite policy
/// (`output::overwrite`, for an output of the general kind), a temporary file created and
/// removed beside it (so a directory without write permission, a read-only file system or a
/// name too long fails now with its own errno, not at the end), then the file-size limit and
/// the free space. Warns on stderr about stale temporary files of the same target and about
/// hard links.
pub fn check_output(path: &Path, estimated_bytes: u64) -> Result<(), Hdf5WriteError> {
    check_output_of(path, estimated_bytes, OutputKind::Result)
}

/// [`check_output`] for an output of `kind` (a checkpoint replaces its own run's checkpoint).
pub fn check_output_of(
    path: &Path,
    estimated_bytes: u64,
    kind: OutputKind,
) -> Result<(), Hdf5WriteError> {
    let target = vet_target(path, kind)?;
    let needed = estimated_bytes.max(estimated_size(0, 0, 0));
    for stale in stale_temporaries(&target.file) {
        crate::output::stdout::notice(&format!(
            "warning: {} is a temporary file left by an earlier erasure write that did not \
             finish (its process is no longer running); erasure does not delete it: \
             `rm {}` if you do not need it",
            stale.display(),
            stale.display()
        ));
    }
    let tmp_path = temporary_path(&target.file)?;
    remove_own_stale(&tmp_path);
    let tmp = Temporary::register(tmp_path);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.path)
        .map_err(|e| write_error(&target, Some(needed), "create a file in its directory", e))?;
    drop(tmp);
    if file_size_limit().is_some_and(|limit| limit < needed) {
        return Err(too_large(&target, Some(needed)));
    }
    if let Some(available) = available_bytes(&target.directory())
        && available < needed
    {
        return Err(no_space(&target, Some(needed)));
    }
    if let Some(meta) = &target.existing
        && meta.nlink() > 1
    {
        crate::output::stdout::notice(&format!(
            "note: {} has {} hard links; the new file will replace this name only (the other \
             links keep the old contents)",
            target.shown,
            meta.nlink()
        ));
    }
    Ok(())
}

/// [`check_output`] with no size estimate.
pub fn check_writable(path: &Path) -> Result<(), Hdf5WriteError> {
    check_output(path, 0)
}

/// Check, before a long computation, a directory that outputs will be written into
/// (`figures --out DIR`), creating it if absent: refused when it is a symlink loop, a symlink
/// to a missing directory, not a directory, or cannot take a file (a file is created and
/// removed in it, so a read-only file system or a missing write permission is named by its
/// errno), or when its file system has less than `estimated_bytes` free.
pub fn check_directory(dir: &Path, estimated_bytes: u64) -> Result<(), Hdf5WriteError> {
    let shown = dir.display().to_string();
    let refuse = |reason: String| Hdf5WriteError::Refused {
        path: shown.clone(),
        reason,
    };
    let io = |action, source| Hdf5WriteError::Io {
        path: shown.clone(),
        action,
        source,
    };
    match std::fs::symlink_metadata(dir) {
        Err(e) if e.kind() == ErrorKind::NotFound => {
            std::fs::create_dir_all(dir).map_err(|e| io("create the directory", e))?;
        }
        Err(e) => return Err(io("look at the output directory", e)),
        Ok(meta) if meta.file_type().is_symlink() => {
            let points_to = std::fs::read_link(dir)
                .map(|p| p.display().to_string())
                .unwrap_or_else(|_| "?".into());
            match std::fs::metadata(dir) {
                Ok(m) if m.is_dir() => {}
                Ok(_) => {
                    return Err(refuse(format!(
                        "it is a symlink ({points_to}) to something that is not a directory"
                    )));
                }
                Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
                    return Err(refuse(format!("it is a symlink loop ({points_to})")));
                }
                Err(e) if e.kind() == ErrorKind::NotFound => {
                    return Err(refuse(format!(
                        "it is a symlink to a missing directory ({points_to}); create the \
                         directory or remove the link"
                    )));
                }
                Err(e) => return Err(io("follow the symlink", e)),
            }
        }
        Ok(meta) if meta.is_dir() => {}
        Ok(_) => return Err(refuse("it exists and is not a directory".into())),
    }
    let probe = dir.join(format!(".erasure-probe-{}", std::process::id()));
    remove_own_stale(&probe);
    let tmp = Temporary::register(probe);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.path)
        .map_err(|e| io("create a file in it", e))?;
    drop(tmp);
    if let Some(available) = available_bytes(dir)
        && available < estimated_bytes
    {
        return Err(Hdf5WriteError::NoSpace {
            path: shown.clone(),
            directory: shown.clone(),
            available: human_bytes(available),
            needed: format!(", the outputs need about {}", human_bytes(estimated_bytes)),
        });
    }
    Ok(())
}

/// Does this HDF5 error stack (or the io error inside it) say `errno`? The library puts the
/// errno's number ("errno = 28") and its text ("No space left on device") into its stack.
fn says_errno(error: &hdf5::Error, errno: i32) -> bool {
    let text = error.to_string();
    let words = std::io::Error::from_raw_os_error(errno).to_string();
    let words = words.split(" (os error").next().unwrap_or(&words);
    text.contains(&format!("errno = {errno}")) || text.contains(words)
}

/// Create `path` atomically: `fill` writes the contents into a temporary file, which is
/// closed, given the old file's permission bits, and renamed into place; on any failure it is
/// removed and `path` is left as it was. The target is vetted again first (module docs), as
/// an output of the general kind (`output::overwrite`).
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), Hdf5WriteError> {
    write_atomically_as(path, OutputKind::Result, fill)
}

/// [`write_atomically`] of an output of `kind` (`output::overwrite`).
pub fn write_atomically_as(
    path: &Path,
    kind: OutputKind,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), Hdf5WriteError> {
    let target = vet_target(path, kind)?;
    let tmp_path = temporary_path(&target.file)?;
    remove_own_stale(&tmp_path);
    let tmp = Temporary::register(tmp_path);
    let result = (|| {
        let file = hdf5::File::create_excl(&tmp.path)?;
        fill(&file)?;
        file.close()
    })();
    if let Err(source) = result {
        let no_room = says_errno(&source, libc::ENOSPC)
            || available_bytes(&target.directory()).is_some_and(|a| a < 4096);
        let limit_reached = says_errno(&source, libc::EFBIG)
            || file_size_limit()
                .is_some_and(|limit| std::fs::metadata(&tmp.path).is_ok_and(|m| m.len() >= limit));
        return Err(if limit_reached {
            too_large(&target, None)
        } else if no_room {
            no_space(&target, None)
        } else {
            Hdf5WriteError::Hdf5 {
                path: target.shown,
                source,
            }
        });
    }
    if let Some(meta) = &target.existing {
        std::fs::set_permissions(
            &tmp.path,
            std::fs::Permissions::from_mode(meta.permissions().mode() & 0o7777),
        )
        .map_err(|e| {
            write_error(
                &target,
                None,
                "give the new file the old one's permissions",
                e,
            )
        })?;
    }
    std::fs::rename(&tmp.path, &target.file)
        .map_err(|e| write_error(&target, None, "rename the finished file into place", e))?;
    tmp.keep();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_bytes_picks_the_unit() {
        assert_eq!(human_bytes(812), "812 B");
        assert_eq!(human_bytes(70_000), "70.0 kB");
        assert_eq!(human_bytes(1_200_000_000), "1.20 GB");
    }
}
