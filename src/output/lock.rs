//! The exclusive lock of a checkpoint, so that one checkpointed run is continued by one process
//! at a time: two `erasure resume FILE` (or a `resume` and a requeued `run --checkpoint FILE`)
//! would otherwise both compute, and the second would fail at the end, its work in vain.
//!
//! The lock is `flock(LOCK_EX | LOCK_NB)` on a lock file `.NAME.erasure-lock` beside the
//! checkpoint NAME, holding the locking process's PID (for the refusal's message). Not on the
//! checkpoint itself: every save replaces the checkpoint by a new file (an atomic rename), so
//! a lock on its inode would not outlive the first save. The kernel releases the lock when the
//! process ends however it ends (SIGKILL too), so a lock file left behind by a killed process
//! locks nothing; the next run takes it. The file is removed with the temporary files on the
//! exits the process controls (`output::temporary`: a second signal, a failed allocation). The holder removes the file when it lets go; a process
//! that opened the file just before that removal and then gets the lock finds the name gone or
//! naming another file, and starts again, so two processes never both hold a lock of one name.

use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Why the lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error(
        "{checkpoint}: another erasure process{holder} is continuing this checkpoint (it holds \
         the lock {lock}); wait for it to finish or stop it, then run this again"
    )]
    Held {
        checkpoint: String,
        lock: String,
        /// " (PID 1234)" when the lock file says, else empty.
        holder: String,
    },
    #[error("{checkpoint}: cannot {action} its lock file {lock}")]
    Io {
        checkpoint: String,
        lock: String,
        action: &'static str,
        source: std::io::Error,
    },
}

/// A held lock; released, and its file removed, when dropped.
#[derive(Debug)]
pub struct CheckpointLock {
    path: PathBuf,
    file: std::fs::File,
}

/// The lock file of `checkpoint`: `.NAME.erasure-lock` in its directory.
pub fn lock_path(checkpoint: &Path) -> PathBuf {
    let name = checkpoint
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    checkpoint.with_file_name(format!(".{name}.erasure-lock"))
}

/// Take the lock of `checkpoint`, or say which process holds it (module docs).
pub fn lock_checkpoint(checkpoint: &Path) -> Result<CheckpointLock, LockError> {
    let path = lock_path(checkpoint);
    let io = |action, source| LockError::Io {
        checkpoint: checkpoint.display().to_string(),
        lock: path.display().to_string(),
        action,
        source,
    };
    loop {
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| io("create", e))?;
        // SAFETY: flock on a descriptor this function owns.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            let error = std::io::Error::last_os_error();
            if error.raw_os_error() != Some(libc::EWOULDBLOCK) {
                return Err(io("lock", error));
            }
            let mut text = String::new();
            let _ = file.read_to_string(&mut text);
            return Err(LockError::Held {
                checkpoint: checkpoint.display().to_string(),
                lock: path.display().to_string(),
                holder: text
                    .trim()
                    .parse::<u32>()
                    .map_or(String::new(), |pid| format!(" (PID {pid})")),
            });
        }
        // still the file of that name? (its holder may have removed it meanwhile)
        let same = match (file.metadata(), std::fs::metadata(&path)) {
            (Ok(held), Ok(named)) => held.dev() == named.dev() && held.ino() == named.ino(),
            _ => false,
        };
        if !same {
            continue;
        }
        file.set_len(0).map_err(|e| io("write", e))?;
        file.rewind().map_err(|e| io("write", e))?;
        write!(file, "{}", std::process::id()).map_err(|e| io("write", e))?;
        crate::output::temporary::remove_at_exit(&path);
        return Ok(CheckpointLock { path, file });
    }
}

impl Drop for CheckpointLock {
    fn drop(&mut self) {
        // removed while still held, so no other process can hold a lock of this name and
        // lose it here; the descriptor's close then releases the lock
        let _ = std::fs::remove_file(&self.path);
        crate::output::temporary::forget(&self.path);
        let _ = self.file.flush();
    }
}
