//! The `erasure` command line: parse the flags (`cli`), run one command (`commands`), print
//! the error chain and set the exit code. Both modules are private to the binary; they reach
//! the library through the glob import below (`crate::scenario`, `crate::report`, ... are the
//! library's).

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;

#[allow(unused_imports)]
use erasure::*;

mod cli;
mod commands;

mod out_of_memory;

#[global_allocator]
static ALLOCATOR: out_of_memory::ExplainedOutOfMemory = out_of_memory::ExplainedOutOfMemory;

/// Is file descriptor `fd` open? (fcntl F_GETFD fails with EBADF on a closed one.)
#[cfg(unix)]
fn is_open(fd: libc::c_int) -> bool {
    // SAFETY: F_GETFD only reads the descriptor's flags.
    unsafe { libc::fcntl(fd, libc::F_GETFD) != -1 }
}

/// Was stdout closed when the process started? Rust's runtime opens /dev/null (read-write) on
/// a closed standard descriptor before `main`, so a closed stdout shows up as /dev/null opened
/// O_RDWR; a shell's `> /dev/null` opens it write-only. (`<> /dev/null` on stdout would be
/// taken for a closed one: an error then, not lost results.)
#[cfg(unix)]
fn stdout_was_closed() -> bool {
    if !is_open(1) {
        return true;
    }
    // SAFETY: fstat/stat write into a zeroed stat; fcntl F_GETFL only reads flags.
    unsafe {
        let mut out: libc::stat = std::mem::zeroed();
        let mut null: libc::stat = std::mem::zeroed();
        if libc::fstat(1, &mut out) != 0 || libc::stat(c"/dev/null".as_ptr(), &mut null) != 0 {
            return false;
        }
        let same = out.st_dev == null.st_dev && out.st_ino == null.st_ino;
        same && (libc::fcntl(1, libc::F_GETFL) & libc::O_ACCMODE) == libc::O_RDWR
    }
}

/// Open /dev/null on a closed standard descriptor, so that no file the program opens later
/// (a scenario, an HDF5 file) is handed fd 0, 1 or 2 and then receives the results or messages.
#[cfg(unix)]
fn fill_closed_standard_descriptor(fd: libc::c_int) {
    if !is_open(fd) {
        // SAFETY: open returns the lowest free descriptor, here `fd` itself when the lower ones
        // are open (they are filled in order 0, 1, 2); a path literal is NUL-terminated.
        unsafe {
            let opened = libc::open(c"/dev/null".as_ptr(), libc::O_RDWR);
            if opened >= 0 && opened != fd {
                libc::dup2(opened, fd);
                libc::close(opened);
            }
        }
    }
}

/// Under an address-space or data limit (`ulimit -v`, `ulimit -d`), one glibc malloc arena:
/// glibc gives each thread that allocates an arena of its own and reserves 64 MB of address
/// space for each, so with a few threads the limit is spent on reservations and allocations
/// fail while the memory check (`scenario::limits`) saw plenty left. Without such a limit the
/// default (arenas per thread, less contention) stays.
fn limit_malloc_arenas() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let limited = [libc::RLIMIT_AS, libc::RLIMIT_DATA]
            .into_iter()
            .any(|resource| erasure::scenario::limits::soft_rlimit(resource).is_some());
        if limited {
            // SAFETY: called before any other thread exists; M_ARENA_MAX takes a count.
            unsafe { libc::mallopt(libc::M_ARENA_MAX, 1) };
        }
    }
}

fn main() -> ExitCode {
    erasure::provenance::record_git_commit(env!("ERASURE_GIT_COMMIT"));
    // Rust ignores SIGPIPE, so printing into a closed pipe (`erasure analytic | head`) would
    // fail; a command-line tool should stop quietly as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: called before any other thread exists; SIG_DFL is a valid disposition.
    // SIGXFSZ (a write past `ulimit -f`) would end the process silently with a temporary file
    // left behind; ignored, the write fails with EFBIG instead, which `output::h5file` reports
    // naming the file-size limit, removing the temporary file and leaving the old file alone.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    limit_malloc_arenas();
    #[cfg(unix)]
    let stdout_closed = {
        let closed = stdout_was_closed();
        for fd in 0..=2 {
            fill_closed_standard_descriptor(fd);
        }
        closed
    };
    #[cfg(not(unix))]
    let stdout_closed = false;
    let cli = cli::Cli::parse();
    let result = if stdout_closed {
        Err(anyhow::anyhow!(
            "stdout is closed: erasure prints its results there, so nothing was run"
        ))
    } else {
        cli::execute(cli)
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            // Under MPI, a failure before the run is said once, by the lowest failed rank.
            #[cfg(feature = "mpi")]
            if !commands::mpi::report_error(&error) {
                return ExitCode::FAILURE;
            }
            // Not eprintln!: it panics when stderr fails, and the exit code says enough then.
            let mut err = std::io::stderr().lock();
            let mut shown = error.to_string();
            let _ = writeln!(err, "erasure: error: {shown}");
            for cause in error.chain().skip(1) {
                // Skip a cause the lines above already say (a wrapper that repeats its source).
                let cause = cause.to_string();
                if !shown.contains(&cause) {
                    let _ = writeln!(err, "  caused by: {cause}");
                    shown.push('\n');
                    shown.push_str(&cause);
                }
            }
            #[cfg(feature = "mpi")]
            commands::mpi::finalize_after_report();
            ExitCode::FAILURE
        }
    }
}
