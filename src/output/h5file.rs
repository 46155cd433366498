//! HDF5 plumbing shared by every writer: text attributes, datasets with a `units` attribute,
//! the provenance every file carries, and a safe, atomic creation of the file.
//!
//! # What a write may and may not do (issue 8)
//! - **Refused targets.** An output path that is, or resolves to (same device and inode), a
//!   scenario file this process read ([`crate::scenario::loaded_files`]); a directory, a device,
//!   a FIFO or a socket; an existing file with no write bit; a name the directory cannot hold.
//!   [`check_output`] refuses these before the computation, and [`write_atomically`] checks
//!   again just before writing.
//! - **Symlinks are written through**: an output path that is a symlink to an existing file
//!   replaces the file it points to (the link is kept and still points to it, now holding the
//!   new contents). A dangling symlink is refused. Both checks above apply to the target.
//! - **An existing file keeps its permission bits** (the new file gets them before the rename).
//!   The new file is a new inode: other hard links to the old file keep the old contents (a
//!   notice on stderr says so when the old file has more than one link).
//! - **Free space** is checked up front against an estimate of the file's size
//!   ([`estimated_size`]): statvfs's space available to us in the target's directory must
//!   exceed it. A write that still runs out of space says "no space left on device" plainly
//!   rather than handing on the HDF5 library's error stack.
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

use hdf5::types::VarLenUnicode;
use std::ffi::{OsStr, OsString};
use std::io::ErrorKind;
use std::os::unix::ffi::{OsStrExt, OsStringExt};
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Mutex, OnceLock};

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

/// Open an HDF5 file this program wrote, for reading back (a job-array part, a checkpoint);
/// the reason in words when it cannot be opened.
pub fn open_to_read(path: &Path) -> Result<hdf5::File, String> {
    hdf5::File::open(path)
        .map_err(|e| format!("HDF5 cannot open it (truncated, or not HDF5?): {e}"))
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

/// The longest file name (bytes) the usual Linux file systems hold (NAME_MAX).
const NAME_MAX: usize = 255;

const TEMP_MARK: &str = ".erasure-tmp-";

/// 64-bit FNV-1a (Fowler, Noll, Vo): a fixed, documented hash, so that another run (another
/// build) derives the same temporary name for the same target.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The part of a temporary name before the PID: `.NAME.erasure-tmp-`, NAME shortened (see the
/// module docs) so that the whole name with a 10-digit PID fits in NAME_MAX bytes.
fn temporary_prefix(name: &OsStr) -> OsString {
    let bytes = name.as_bytes();
    let room = NAME_MAX - 1 - TEMP_MARK.len() - 10;
    let mut prefix = vec![b'.'];
    if bytes.len() <= room {
        prefix.extend_from_slice(bytes);
    } else {
        let keep = room - 17;
        prefix.extend_from_slice(&bytes[..keep]);
        prefix.extend_from_slice(format!("~{:016x}", fnv1a(bytes)).as_bytes());
    }
    prefix.extend_from_slice(TEMP_MARK.as_bytes());
    OsString::from_vec(prefix)
}

fn temporary_path(target: &Path) -> Result<PathBuf, Hdf5WriteError> {
    let name = target.file_name().ok_or_else(|| Hdf5WriteError::BadPath {
        path: target.display().to_string(),
    })?;
    let mut tmp = temporary_prefix(name);
    tmp.push(std::process::id().to_string());
    Ok(target.with_file_name(tmp))
}

// ---- temporary files removed on signals ------------------------------------------------------

/// The temporary files this process is writing now.
fn temporaries() -> &'static Mutex<Vec<PathBuf>> {
    static LIST: OnceLock<Mutex<Vec<PathBuf>>> = OnceLock::new();
    LIST.get_or_init(|| Mutex::new(Vec::new()))
}

/// Install (once) the thread that removes the registered temporary files on SIGINT, SIGTERM or
/// SIGHUP and then ends the process with the signal's default action. Until the first write no
/// handler is installed and the signals keep their default action; afterwards, with no
/// temporary file registered, the handler only re-raises.
fn install_signal_cleanup() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return; // without the handler the drop guard still covers every other exit path
        };
        let _ = std::thread::Builder::new()
            .name("erasure-signal-cleanup".into())
            .spawn(move || {
                for signal in signals.forever() {
                    // the first signal while deferred is the caller's to act on
                    if DEFERRED.load(Ordering::SeqCst)
                        && PENDING
                            .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
                            .is_ok()
                    {
                        continue;
                    }
                    let list = temporaries().lock().unwrap_or_else(|e| e.into_inner());
                    for path in list.iter() {
                        let _ = std::fs::remove_file(path);
                    }
                    let _ = signal_hook::low_level::emulate_default_handler(signal);
                    std::process::exit(128 + signal);
                }
            });
    });
}

static DEFERRED: AtomicBool = AtomicBool::new(false);
static PENDING: AtomicI32 = AtomicI32::new(0);

/// From now on, the first SIGINT, SIGTERM or SIGHUP does not end the process: it is recorded
/// for [`pending_signal`], so a long computation can stop at a safe point and save its state
/// (`erasure run --checkpoint`). A second signal ends the process as before (temporary files
/// removed, default action).
pub fn defer_termination_signals() {
    install_signal_cleanup();
    DEFERRED.store(true, Ordering::SeqCst);
}

/// The signal received since [`defer_termination_signals`], if any.
pub fn pending_signal() -> Option<i32> {
    match PENDING.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// A registered temporary file: removed (and unregistered) when dropped, unless `keep`, and
/// unless something of that name was there before (then the creation fails and that is left).
struct Temporary {
    path: PathBuf,
    ours: bool,
    remove: bool,
}

impl Temporary {
    fn register(path: PathBuf) -> Temporary {
        install_signal_cleanup();
        let ours = std::fs::symlink_metadata(&path).is_err();
        if ours {
            temporaries()
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(path.clone());
        }
        Temporary {
            path,
            ours,
            remove: true,
        }
    }

    /// The file was renamed into place: nothing to remove.
    fn keep(mut self) {
        self.remove = false;
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if self.ours && self.remove {
            let _ = std::fs::remove_file(&self.path);
        }
        let mut list = temporaries().lock().unwrap_or_else(|e| e.into_inner());
        list.retain(|p| p != &self.path);
    }
}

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

/// Resolve and vet the target (every refusal of the module docs except free space).
fn vet_target(path: &Path) -> Result<Target, Hdf5WriteError> {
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
        Ok(meta) if meta.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(resolved) => {
                let meta = std::fs::metadata(&resolved).map_err(|source| Hdf5WriteError::Io {
                    path: shown.clone(),
                    action: "look at the symlink's target",
                    source,
                })?;
                (resolved, Some(meta))
            }
            Err(_) => {
                return Err(refuse(format!(
                    "it is a symlink to a missing file ({}); erasure writes through symlinks \
                     only to existing files",
                    std::fs::read_link(path)
                        .map(|p| p.display().to_string())
                        .unwrap_or_else(|_| "?".into())
                )));
            }
        },
        Ok(meta) => (path.to_path_buf(), Some(meta)),
    };
    if let Some(meta) = &existing {
        let kind = meta.file_type();
        let what = if kind.is_dir() {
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
        };
        if let Some(what) = what {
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
/// f_frsize), or None if statvfs fails.
fn available_bytes(dir: &Path) -> Option<u64> {
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a NUL-terminated path and `s` a valid, writable statvfs.
    if unsafe { libc::statvfs(c.as_ptr(), &mut s) } != 0 {
        return None;
    }
    Some((s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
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

/// Is process `pid` running? (kill(pid, 0): ESRCH means it is not.)
fn process_is_running(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: signal 0 only checks that the process exists.
    unsafe { libc::kill(pid, 0) == 0 || *libc::__errno_location() != libc::ESRCH }
}

/// The temporary files of `target` (see the module docs) left by processes no longer running.
pub fn stale_temporaries(target: &Path) -> Vec<PathBuf> {
    let Some(name) = target.file_name() else {
        return Vec::new();
    };
    let prefix = temporary_prefix(name);
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut stale: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let file_name = entry.file_name();
            let pid = file_name.as_bytes().strip_prefix(prefix.as_bytes())?;
            let pid: u32 = std::str::from_utf8(pid).ok()?.parse().ok()?;
            (pid != std::process::id() && !process_is_running(pid)).then(|| entry.path())
        })
        .collect();
    stale.sort();
    stale
}

/// A regular file under our own temporary name was left by an earlier process that had our
/// PID: certainly not being written now (we are that PID and have not created it), and
/// certainly named by erasure for this target, so it is removed. Anything else of that name
/// (a directory, a symlink) is left for `create_new` to refuse.
fn remove_own_stale(tmp: &Path) {
    if std::fs::symlink_metadata(tmp).is_ok_and(|m| m.file_type().is_file()) {
        let _ = std::fs::remove_file(tmp);
    }
}

/// Check, before a long computation, that `path` can receive an output file of about
/// `estimated_bytes` (0: unknown): every refusal of the module docs, the free space, and a
/// temporary file created and removed beside it (so a directory without write permission or a
/// name too long fails now, not at the end). Warns on stderr about stale temporary files of
/// the same target and about hard links.
pub fn check_output(path: &Path, estimated_bytes: u64) -> Result<(), Hdf5WriteError> {
    let target = vet_target(path)?;
    let needed = estimated_bytes.max(estimated_size(0, 0, 0));
    if let Some(available) = available_bytes(&target.directory())
        && available < needed
    {
        return Err(no_space(&target, Some(needed)));
    }
    for stale in stale_temporaries(&target.file) {
        crate::output::stdout::notice(&format!(
            "warning: {} is a temporary file left by an earlier erasure write that did not \
             finish (its process is no longer running); erasure does not delete it: \
             `rm {}` if you do not need it",
            stale.display(),
            stale.display()
        ));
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
    let tmp_path = temporary_path(&target.file)?;
    remove_own_stale(&tmp_path);
    let tmp = Temporary::register(tmp_path);
    let io = |action, source: std::io::Error| {
        if source.raw_os_error() == Some(libc::ENOSPC) {
            no_space(&target, Some(needed))
        } else {
            Hdf5WriteError::Io {
                path: target.shown.clone(),
                action,
                source,
            }
        }
    };
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.path)
        .map_err(|e| io("create a file beside it", e))?;
    drop(tmp);
    Ok(())
}

/// [`check_output`] with no size estimate.
pub fn check_writable(path: &Path) -> Result<(), Hdf5WriteError> {
    check_output(path, 0)
}

/// Does this HDF5 error stack (or the io error inside it) say ENOSPC?
fn says_no_space(error: &hdf5::Error) -> bool {
    let text = error.to_string();
    text.contains("No space left on device") || text.contains("errno = 28")
}

/// Create `path` atomically: `fill` writes the contents into a temporary file, which is
/// closed, given the old file's permission bits, and renamed into place; on any failure it is
/// removed and `path` is left as it was. The target is vetted again first (module docs).
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), Hdf5WriteError> {
    let target = vet_target(path)?;
    let tmp_path = temporary_path(&target.file)?;
    remove_own_stale(&tmp_path);
    let tmp = Temporary::register(tmp_path);
    let result = (|| {
        let file = hdf5::File::create_excl(&tmp.path)?;
        fill(&file)?;
        file.close()
    })();
    if let Err(source) = result {
        let no_room = says_no_space(&source)
            || available_bytes(&target.directory()).is_some_and(|a| a < 4096);
        return Err(if no_room {
            no_space(&target, None)
        } else {
            Hdf5WriteError::Hdf5 {
                path: target.shown,
                source,
            }
        });
    }
    let io = |action, source: std::io::Error| {
        if source.raw_os_error() == Some(libc::ENOSPC) {
            no_space(&target, None)
        } else {
            Hdf5WriteError::Io {
                path: target.shown.clone(),
                action,
                source,
            }
        }
    };
    if let Some(meta) = &target.existing {
        std::fs::set_permissions(
            &tmp.path,
            std::fs::Permissions::from_mode(meta.permissions().mode() & 0o7777),
        )
        .map_err(|e| io("give the new file the old one's permissions", e))?;
    }
    std::fs::rename(&tmp.path, &target.file)
        .map_err(|e| io("rename the finished file into place", e))?;
    tmp.keep();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_fit_the_name_limit_and_are_stable() {
        let long = "a".repeat(253);
        let p = temporary_path(Path::new(&long)).unwrap();
        assert!(p.file_name().unwrap().len() <= NAME_MAX);
        assert_eq!(temporary_path(Path::new(&long)).unwrap(), p);
        // two long names that differ only at the end get different temporary names
        let other = format!("{}b", "a".repeat(252));
        assert_ne!(
            temporary_prefix(OsStr::new(&other)),
            temporary_prefix(OsStr::new(&long))
        );
        let short = temporary_path(Path::new("dir/run.h5")).unwrap();
        assert_eq!(
            short,
            PathBuf::from(format!("dir/.run.h5.erasure-tmp-{}", std::process::id()))
        );
    }

    #[test]
    fn human_bytes_picks_the_unit() {
        assert_eq!(human_bytes(812), "812 B");
        assert_eq!(human_bytes(70_000), "70.0 kB");
        assert_eq!(human_bytes(1_200_000_000), "1.20 GB");
    }
}
