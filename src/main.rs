//! The `erasure` command line: parse the flags (`cli`), run one command (`commands`), print
//! the error chain and set the exit code. Both modules are private to the binary; they reach
//! the library through the glob import below (`crate::scenario`, `crate::report`, ... are the
//! library's).

use clap::Parser;
#[allow(unused_imports)]
use erasure::*;
use std::process::ExitCode;

mod cli;
mod commands;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`erasure analytic | head`) would
    // panic; a command-line tool should stop quietly as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: called before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = cli::Cli::parse();
    match cli::execute(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("erasure: error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
