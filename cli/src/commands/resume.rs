//! Checkpointed runs. The run itself (the epochs, the saves, the checks of memory and space,
//! the summary) is the library's `drive::checkpointed`; this module and `run` parse the flags,
//! `commands::common::drive_checkpointed` handles the signals and prints.
//!
//! `erasure run [SCENARIO] --checkpoint FILE.h5 --checkpoint-every-gyr X [--out RUN.h5]
//! [--per-star] [--json]` runs the ensemble time-major (`montecarlo::checkpoint`: every star held
//! in memory, advanced epoch by epoch) and saves the whole run state to FILE.h5
//! (`output::checkpoint`) after every epoch of X Gyr of simulated time (rounded up to the next
//! output time), and once more when every star has reached the end. `erasure resume FILE.h5
//! [--threads N]` continues from the saved state with the scenario and flags the run was started
//! with; the table, the JSON and RUN.h5 are then those of the uninterrupted run bit for bit
//! (provenance's command line aside; `cli/tests/cli/checkpoints.rs` kills a run with SIGKILL and checks).
//! Once the outputs are written the checkpoint is removed (the run is complete; it holds nothing
//! the outputs do not).
//!
//! `run --checkpoint FILE` with FILE already there continues from it when it is a checkpoint of
//! the same run (same program, resolved scenario and flags; only X may change), so a requeued
//! batch job that repeats its command line resumes; a checkpoint of another scenario, version
//! or flags is refused, never overwritten, and any other file is replaced only with `--force`
//! (`output::overwrite`; a part or a scenario never).
//!
//! One process at a time: `resume` and `run --checkpoint` take the checkpoint's exclusive lock
//! (`output::lock`) before anything else, so a second one is refused at once, naming the
//! first's PID, instead of computing the same run again and failing at the end.
//!
//! `resume --json` prints the JSON of `run --json` (also for a run started without --json;
//! the checkpoint keeps the flags the run was started with). `resume --force` lets the run's
//! `--out` replace a file that has appeared there since.
//!
//! Memory and space: before the run the state's size is checked against the memory still
//! available (`scenario::limits::available_memory`: the least of MemAvailable, the cgroup
//! limits less their usage, and RLIMIT_AS / RLIMIT_DATA less what is mapped; the message names
//! the limit that binds), and the checkpoint path against the size of the largest checkpoint
//! the run will still write (`drive::checkpointed::checkpoint_estimate`: measured from the
//! checkpoint being resumed; nothing at all when the run is complete and only its outputs
//! remain).
//!
//! Signals: SIGINT, SIGTERM or SIGHUP during the run stops it at the next star (each star is
//! left where it got to), writes a final checkpoint and ends the process with that signal
//! (a non-zero status); a second signal ends it at once, as without a checkpoint
//! (`output::h5file::defer_termination_signals`).
//!
//! Faults: before any computation the checkpoint path is vetted as every output is
//! (`h5file::check_output`: a directory without write permission, a read-only file, a missing
//! directory, the scenario file, too little space, all refused by name); a checkpoint that cannot
//! be written later (its directory vanished, the disk filled) stops the run with an error naming
//! the file, leaving no partial file (writes are atomic) and the previous checkpoint intact; a
//! final output that cannot be written leaves the complete checkpoint, from which `erasure
//! resume` writes the outputs without recomputing. A corrupted checkpoint is refused by name
//! (`output::checkpoint::read_checkpoint`: CRC-32 over its content), as is a state inconsistent
//! with its scenario (`RunState::validate`).

use crate::drive::checkpointed;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The checkpoint (`erasure run --checkpoint FILE.h5` or `erasure orbits --checkpoint FILE.h5`).
    #[arg(value_name = "FILE.h5")]
    pub checkpoint: PathBuf,
    /// Worker threads (never changes a number in the results); at most the machine's cores.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// Print the finished run as one JSON object on stdout (the JSON of `erasure run --json`),
    /// also when the run was started without --json.
    #[arg(long)]
    pub json: bool,
    // --force: the run's --out may replace a file that has appeared there since the run began
    #[command(flatten)]
    pub force: super::ForceArg,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    args.force.apply();
    let threads = super::common::capped_threads(args.threads);
    // an orbit ensemble's checkpoint (`erasure orbits --checkpoint`, `drive::orbits`)
    if crate::output::orbit_checkpoint::is_orbit_checkpoint(&args.checkpoint) {
        let crate::drive::orbits::OrbitResumed { scenario, pending } =
            crate::drive::orbits::resume(&args.checkpoint)?;
        let json = pending.flags.json || args.json;
        return super::common::drive_orbits(&scenario, pending, threads, json);
    }
    let checkpointed::Resumed {
        scenario,
        setup,
        pending,
    } = checkpointed::resume(&args.checkpoint)?;
    // JSON: the run was started with --json, or `resume --json` asks for it (the checkpoint
    // keeps the flags the run was started with).
    let json = pending.flags.json || args.json;
    super::common::drive_checkpointed(&scenario, &setup, pending, threads, json)
}
