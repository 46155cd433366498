use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = erasure::cli::Cli::parse();
    match erasure::cli::execute(cli) {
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
