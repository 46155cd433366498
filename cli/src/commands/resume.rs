//! Checkpointed runs.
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
//! the run will still write ([`checkpoint_estimate`]: measured from the checkpoint being
//! resumed; nothing at all when the run is complete and only its outputs remain).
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

use crate::montecarlo::checkpoint::{RunState, bytes_per_star, epoch_ends};
use crate::montecarlo::summary::{Predictions, RunSetup, summarise};
use crate::output::checkpoint::{CheckpointError, RunFlags, read_checkpoint, write_checkpoint};
use crate::output::h5file;
use crate::output::lock::{CheckpointLock, lock_checkpoint};
use crate::output::stdout::{emit, notice};
use crate::scenario::Scenario;
use crate::units;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The checkpoint (`erasure run --checkpoint FILE.h5`).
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
    let path = &args.checkpoint;
    // the lock first: a second resume of this checkpoint is refused before it reads anything
    let lock = lock_checkpoint(path)?;
    let checkpoint = read_checkpoint(path)?;
    let scenario = crate::scenario::parse(&checkpoint.scenario_toml, &checkpoint.scenario_source)
        .map_err(|e| {
        anyhow::anyhow!(e).context(format!("{}: its scenario does not load", path.display()))
    })?;
    anyhow::ensure!(
        scenario.seed == checkpoint.seed,
        "{}: its seed attribute {} is not its scenario's seed {}",
        path.display(),
        checkpoint.seed,
        scenario.seed
    );
    let setup = crate::report::run::setup(&scenario)?;
    vet_outputs(&scenario, &setup, &checkpoint.flags)?;
    let threads = super::run::capped_threads(args.threads);
    drive(
        &scenario,
        &setup,
        Held {
            path,
            lock,
            json: checkpoint.flags.json || args.json,
        },
        &checkpoint.flags,
        Some(checkpoint.state),
        threads,
    )
}

/// The checkpoint a run writes and its lock (`output::lock`, held until the run ends), and
/// how the finished run is printed.
struct Held<'a> {
    path: &'a Path,
    lock: CheckpointLock,
    /// JSON: the run was started with --json, or `resume --json` asks for it (the checkpoint
    /// keeps the flags the run was started with).
    json: bool,
}

/// `erasure run ... --checkpoint FILE --checkpoint-every-gyr X` (module docs), after `run` has
/// loaded the scenario and vetted `--out`.
pub fn start(
    scenario: &Scenario,
    setup: &RunSetup,
    path: &Path,
    flags: RunFlags,
    threads: usize,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        flags.every_gyr.is_finite() && flags.every_gyr > 0.0,
        "--checkpoint-every-gyr {}: allowed: a time > 0 (Gyr of simulated time between saves)",
        flags.every_gyr
    );
    if let Some(out) = &flags.out {
        anyhow::ensure!(
            !same_file(out, path),
            "--checkpoint {}: it is the --out file; choose another name",
            path.display()
        );
    }
    let lock = lock_checkpoint(path)?;
    let held = Held {
        path,
        lock,
        json: flags.json,
    };
    if std::fs::symlink_metadata(path).is_err() {
        return drive(scenario, setup, held, &flags, None, threads);
    }
    // An existing file: continue it if it is this run's checkpoint; a checkpoint of another
    // run is never replaced; any other file only with --force (`output::overwrite`, applied
    // again by the first save's checks).
    let checkpoint = match read_checkpoint(path) {
        Ok(checkpoint) => checkpoint,
        Err(CheckpointError::Unreadable(_) | CheckpointError::NotCheckpoint { .. })
            if crate::output::overwrite::replacing_allowed() =>
        {
            return drive(scenario, setup, held, &flags, None, threads);
        }
        Err(e) => {
            return Err(anyhow::anyhow!(e).context(format!(
                "--checkpoint {}: the file exists and is not a checkpoint this run can continue \
                 (erasure replaces an existing file only with --force, and a checkpoint never; \
                 remove it or choose another name)",
                path.display()
            )));
        }
    };
    let differs = |what: &str| {
        anyhow::anyhow!(
            "--checkpoint {}: it is the checkpoint of a run with another {what}; refusing to \
             continue or overwrite it (continue it with `erasure resume {}`, or choose another \
             name)",
            path.display(),
            path.display()
        )
    };
    if checkpoint.scenario_toml != scenario.resolved_toml() {
        return Err(differs("scenario (resolved; root attribute `scenario`)"));
    }
    let old = &checkpoint.flags;
    if (&old.out, old.per_star, old.json) != (&flags.out, flags.per_star, flags.json) {
        return Err(differs("--out, --per-star or --json"));
    }
    drive(
        scenario,
        setup,
        held,
        &flags,
        Some(checkpoint.state),
        threads,
    )
}

/// Are `a` and `b` one file (the same path, or the same device and inode)?
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if std::path::absolute(a).ok() == std::path::absolute(b).ok() {
        return true;
    }
    matches!(
        (std::fs::metadata(a), std::fs::metadata(b)),
        (Ok(x), Ok(y)) if x.dev() == y.dev() && x.ino() == y.ino()
    )
}

/// `--out` of a resumed run vetted as `run` vets it.
fn vet_outputs(scenario: &Scenario, setup: &RunSetup, flags: &RunFlags) -> anyhow::Result<()> {
    if let Some(out) = &flags.out {
        let times = setup.spec.output_times().len() as u64;
        let stars = if flags.per_star { setup.spec.stars } else { 0 };
        h5file::check_output(
            out,
            h5file::estimated_size(
                12 * stars + 12 * times,
                24,
                scenario.resolved_toml().len() as u64,
            ),
        )?;
    }
    Ok(())
}

/// Say where the run stopped and end the process with `signal` (its default action, as an
/// uncheckpointed run would end), after the checkpoint of `state` was saved to `held`.
fn end_by_signal(signal: i32, held: Held, state: &RunState) -> ! {
    let path = held.path;
    drop(held.lock);
    let times = &state.records.times;
    let k = state.reached();
    notice(&format!(
        "interrupted by {}: checkpoint written to {} (every star at t = {:.4} Gyr, {k} of {} \
         output times; {} stars further); continue with `erasure resume {}`",
        signal_name(signal),
        path.display(),
        if k == 0 {
            0.0
        } else {
            units::to_gyr(times[k - 1])
        },
        times.len(),
        state.flights.iter().filter(|f| f.reached > k).count(),
        path.display()
    ));
    let _ = signal_hook::low_level::emulate_default_handler(signal);
    std::process::exit(128 + signal);
}

fn signal_name(signal: i32) -> String {
    match signal {
        libc::SIGINT => "SIGINT".into(),
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGHUP => "SIGHUP".into(),
        s => format!("signal {s}"),
    }
}

/// The size of the largest checkpoint a run will still write (its last), bytes; None if it
/// writes no more (every star has reached the end). Each save writes the whole new file
/// beside the old one (an atomic replacement), so this is what must be free. From a checkpoint
/// of k of n output times: the checkpoint's own size, measured, plus, for each of the n - k
/// times still to come, what a recorded time adds to the accumulator's JSON (the longest
/// recorded entry less an empty one; the star columns do not grow). Before any time is
/// recorded: 8 x (21 + bins) bytes per star and a bound per output time of (bins + 2) x 4
/// power sums of at most 67 limbs of at most 21 characters.
fn checkpoint_estimate(
    spec: &crate::montecarlo::ensemble::EnsembleSpec,
    bins: u64,
    scenario: &Scenario,
    state: Option<&RunState>,
    existing: Option<u64>,
) -> Option<u64> {
    let times = spec.output_times().len() as u64;
    let reached = state.map_or(0, |s| s.reached());
    if reached as u64 == times {
        return None;
    }
    if let (Some(state), Some(size)) = (state, existing)
        && reached > 0
    {
        let length = |t| serde_json::to_string(t).map_or(0, |j| j.len() as u64);
        let per_time = &state.records.per_time;
        let filled = per_time[..reached].iter().map(length).max().unwrap_or(0);
        let empty = per_time[reached..].iter().map(length).min().unwrap_or(0);
        return Some(size + filled.saturating_sub(empty) * (times - reached as u64));
    }
    let bytes = spec.stars * 8 * (21 + bins) + times * (bins + 2) * 4 * 67 * 21;
    Some(h5file::estimated_size(
        bytes / 8,
        4,
        scenario.resolved_toml().len() as u64,
    ))
}

/// The checkpointed run from `state` (None: from t = 0) to its outputs (module docs).
fn drive(
    scenario: &Scenario,
    setup: &RunSetup,
    held: Held,
    flags: &RunFlags,
    state: Option<RunState>,
    threads: usize,
) -> anyhow::Result<()> {
    let path = held.path;
    let spec = &setup.spec;
    let sampler = setup.sampler();
    let bins = crate::montecarlo::EncounterSampler::mass_bin_edges(&sampler).len() - 1;
    let per_star = bytes_per_star(bins) as u64;
    // the held state, and the columns a save builds beside it (8 bytes x (21 + bins) a star)
    let needed = spec.stars * (per_star + 8 * (21 + bins as u64));
    // from here a signal stops the run at the next star and saves it (module docs)
    h5file::defer_termination_signals();
    let memory = crate::scenario::limits::available_memory();
    notice(&format!(
        "checkpointed run: {} stars held in memory, {} bytes each (+ {} bytes while saving) = {}{}",
        spec.stars,
        per_star,
        8 * (21 + bins),
        h5file::human_bytes(needed),
        memory.as_ref().map_or(String::new(), |m| format!(
            " of {} available ({})",
            h5file::human_bytes(m.bytes),
            m.source
        ))
    ));
    if let Some(m) = &memory {
        anyhow::ensure!(
            needed < m.bytes,
            "--checkpoint: the run would hold {} in memory, more than the {} available (the \
             limit that binds: {}); use fewer stars, or split the run into parts \
             (`--star-range A..B --partial`), each checkpointed, or run it without --checkpoint",
            h5file::human_bytes(needed),
            h5file::human_bytes(m.bytes),
            m.source
        );
    }
    let existing = std::fs::metadata(path).ok().map(|m| m.len());
    if let Some(estimate) =
        checkpoint_estimate(spec, bins as u64, scenario, state.as_ref(), existing)
    {
        h5file::check_output_of(path, estimate, h5file::OutputKind::Checkpoint).map_err(|e| {
            anyhow::anyhow!(e).context(format!(
                "{}: every save writes a whole new checkpoint of about {} beside the old one \
                 before replacing it, so that much must be free",
                path.display(),
                h5file::human_bytes(estimate)
            ))
        })?;
    }

    let predictions = Predictions::new(setup);
    let free = Some(predictions.free_series());
    let dynamics = setup.dynamics();
    let edges = crate::montecarlo::EncounterSampler::mass_bin_edges(&sampler).to_vec();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| super::threads_failed(threads.max(1), e))?;
    let mut state = match state {
        Some(state) => {
            state.validate(spec, &edges, free).map_err(|e| {
                anyhow::anyhow!(
                    "{}: not a usable erasure checkpoint of its scenario: {e}",
                    path.display()
                )
            })?;
            let k = state.reached();
            notice(&format!(
                "resuming from {}: every star at t = {:.4} Gyr ({k} of {} output times)",
                path.display(),
                if k == 0 {
                    0.0
                } else {
                    units::to_gyr(state.records.times[k - 1])
                },
                state.records.times.len()
            ));
            state
        }
        None => pool.install(|| RunState::new(spec, &dynamics, &sampler, free)),
    };
    let times = state.records.times.clone();
    let provenance = crate::provenance::Provenance::of(scenario);
    let save = |state: &RunState| {
        let clock = std::time::Instant::now();
        write_checkpoint(path, &provenance, &scenario.source, flags, state).map_err(|e| {
            anyhow::anyhow!(e).context(format!(
                "the checkpoint {} was not saved (the run stops; the previous checkpoint, if \
                 any, is intact)",
                path.display()
            ))
        })?;
        let k = state.reached();
        notice(&format!(
            "checkpoint saved to {}: every star at t = {:.4} Gyr ({k} of {} output times); {} in \
             {:.3} s",
            path.display(),
            if k == 0 {
                0.0
            } else {
                units::to_gyr(times[k - 1])
            },
            times.len(),
            std::fs::metadata(path).map_or("?".into(), |m| h5file::human_bytes(m.len())),
            clock.elapsed().as_secs_f64()
        ));
        anyhow::Ok(())
    };
    let total = spec.stars * times.len() as u64;
    let done: u64 = state.flights.iter().map(|f| f.reached as u64).sum();
    let bar = super::run::progress_bar(total);
    if let Some(b) = &bar {
        b.set_position(done);
    }
    let progress = |n: u64| {
        if let Some(b) = &bar {
            b.inc(n);
        }
    };
    let stop = || h5file::pending_signal().is_some();
    for end in epoch_ends(&times, units::from_gyr(flags.every_gyr)) {
        if end <= state.reached() {
            continue;
        }
        pool.install(|| state.advance(end, &dynamics, &sampler, &stop, &progress));
        save(&state)?;
        if let Some(signal) = h5file::pending_signal() {
            if let Some(b) = &bar {
                b.abandon();
            }
            end_by_signal(signal, held, &state);
        }
    }
    // a signal after the last save: the checkpoint holds the complete run
    if let Some(signal) = h5file::pending_signal() {
        end_by_signal(signal, held, &state);
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let (accumulator, rows) = pool.install(|| state.finish(flags.per_star));
    let mut summary = summarise(setup, &predictions, &accumulator);
    summary.hybrid = sampler.diagnostics().cloned();
    super::run::hybrid_warning(&summary);
    emit(&super::run::render(&summary, scenario, threads, held.json)?)?;
    if let Some(out) = &flags.out {
        crate::output::hdf5::write_run(
            out,
            &summary,
            flags.per_star.then_some(&rows[..]),
            &scenario.resolved_toml(),
        )
        .map_err(|e| {
            anyhow::anyhow!(e).context(format!(
                "the run is complete in the checkpoint {}: `erasure resume {}` writes the \
                 outputs again without recomputing",
                path.display(),
                path.display()
            ))
        })?;
        if !held.json {
            emit(&format!("written: {}\n", out.display()))?;
        }
    }
    std::fs::remove_file(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot remove the checkpoint: {e}", path.display()))?;
    drop(held.lock);
    notice(&format!(
        "run complete: checkpoint {} removed",
        path.display()
    ));
    Ok(())
}
