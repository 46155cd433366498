//! Temporary files of the atomic writes (`output::h5file`): their names beside the target,
//! their removal on every exit path the process controls (a drop guard; a `signal-hook` thread
//! for SIGINT, SIGTERM and SIGHUP), the deferral of those signals for a checkpointed run, and
//! the report of temporary files left by a process that no longer runs. The module docs of
//! `output::h5file` say what is guaranteed.

use crate::output::h5file::Hdf5WriteError;
use std::ffi::{OsStr, OsString};
use std::os::unix::ffi::{OsStrExt, OsStringExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Mutex, OnceLock};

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

pub(crate) fn temporary_path(target: &Path) -> Result<PathBuf, Hdf5WriteError> {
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

/// Remove the registered temporary files without allocating, for a process that is about to
/// end because an allocation failed (`main`'s allocator): the list is only read if no other
/// thread holds it, and each path is copied into a fixed buffer for unlink(2).
pub fn remove_temporaries_without_allocating() {
    let Ok(list) = temporaries().try_lock() else {
        return;
    };
    for path in list.iter() {
        let bytes = path.as_os_str().as_bytes();
        let mut buffer = [0u8; 4096];
        if bytes.len() < buffer.len() {
            buffer[..bytes.len()].copy_from_slice(bytes);
            // SAFETY: `buffer` is NUL-terminated (zeroed beyond the path's bytes).
            unsafe { libc::unlink(buffer.as_ptr().cast()) };
        }
    }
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

/// Register `path` (a file of ours that only means something while this process runs: a
/// checkpoint's lock file, `output::lock`) for removal with the temporary files, on a signal
/// or a failed allocation; [`forget`] undoes it when the file is removed the ordinary way.
pub(crate) fn remove_at_exit(path: &Path) {
    install_signal_cleanup();
    temporaries()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(path.to_path_buf());
}

/// Undo [`remove_at_exit`].
pub(crate) fn forget(path: &Path) {
    temporaries()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != path);
}

/// A registered temporary file: removed (and unregistered) when dropped, unless `keep`, and
/// unless something of that name was there before (then the creation fails and that is left).
pub(crate) struct Temporary {
    pub(crate) path: PathBuf,
    ours: bool,
    remove: bool,
}

impl Temporary {
    pub(crate) fn register(path: PathBuf) -> Temporary {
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
    pub(crate) fn keep(mut self) {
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
pub(crate) fn remove_own_stale(tmp: &Path) {
    if std::fs::symlink_metadata(tmp).is_ok_and(|m| m.file_type().is_file()) {
        let _ = std::fs::remove_file(tmp);
    }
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
}
