//! Printing results to stdout without panicking.
//!
//! `println!` panics when stdout fails (`erasure analytic > /dev/full`: ENOSPC; stdout closed:
//! EBADF). Every command instead renders its table or JSON into a `String` and hands it to
//! [`emit`], which writes and flushes it and turns a failure into an error naming stdout, so the
//! process exits non-zero with a message. A closed pipe (`erasure analytic | head`) still ends
//! the process quietly: `main` restores SIGPIPE's default action, so the write never returns.

use std::io::Write;

/// Why the results could not be printed.
#[derive(Debug, thiserror::Error)]
#[error("cannot write the results to stdout")]
pub struct StdoutError(#[from] pub std::io::Error);

/// Write `text` to stdout and flush it.
pub fn emit(text: &str) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

/// Write a one-line notice (a warning, a capped flag) to stderr as `erasure: TEXT`. A failing
/// stderr is ignored: a notice is never worth failing a command for, and `eprintln!` would panic.
pub fn notice(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "erasure: {text}");
}
