//! The checkpointed run: the ensemble run time-major (`montecarlo::checkpoint`: every star held
//! in memory, advanced epoch by epoch), its whole state saved to a checkpoint
//! (`output::checkpoint`) after every epoch of `every_gyr` of simulated time (rounded up to the
//! next output time) and once more when every star has reached the end, then summarised as the
//! uninterrupted run is, bit for bit.
//!
//! Three calls: [`start`] (a new run, or the continuation of an existing checkpoint of the same
//! run) or [`resume`] (a checkpoint alone: its scenario and flags are the run's) give a
//! [`Pending`] run holding the checkpoint's exclusive lock (`output::lock`: a second process is
//! refused at once, naming the first's PID); [`drive`] runs it to the end or to a stop the
//! [`Observer`] asks for, saving as it goes. A stopped run has saved its last checkpoint and
//! says where every star is ([`Stopped`]); a complete one gives its summary ([`Completed`]),
//! whose outputs the caller writes once it has shown the results
//! ([`Completed::write_outputs`]), before it removes the checkpoint
//! ([`Completed::remove_checkpoint`]: it holds nothing the outputs do not).
//!
//! Memory and space: before the run the state's size is checked against the memory still
//! available (`scenario::limits::available_memory`, naming the limit that binds), and the
//! checkpoint path against the size of the largest checkpoint the run will still write
//! ([`checkpoint_estimate`]). A checkpoint that cannot be written stops the run with an error
//! naming the file and the previous checkpoint intact (writes are atomic); an output that
//! cannot be written leaves the complete checkpoint, from which [`resume`] writes the outputs
//! without recomputing.

use super::{DriveError, Observer};
use crate::montecarlo::checkpoint::{RunState, bytes_per_star, epoch_ends};
use crate::montecarlo::ensemble::StarRow;
use crate::montecarlo::summary::{Predictions, RunSetup, RunSummary, summarise};
use crate::output::checkpoint::{CheckpointError, RunFlags, read_checkpoint, write_checkpoint};
use crate::output::h5file;
use crate::output::lock::{CheckpointLock, lock_checkpoint};
use crate::scenario::Scenario;
use crate::units;
use std::path::{Path, PathBuf};

/// A run ready to be driven: its checkpoint, locked until the run ends, its flags and, when it
/// continues a checkpoint, the state saved there.
pub struct Pending {
    path: PathBuf,
    lock: CheckpointLock,
    /// The flags the run was started with (a resumed run: those saved in its checkpoint).
    pub flags: RunFlags,
    state: Option<RunState>,
}

/// A checkpoint opened by [`resume`]: its scenario, the run's setup and the pending run.
pub struct Resumed {
    pub scenario: Scenario,
    pub setup: RunSetup,
    pub pending: Pending,
}

/// How far a stopped run got; its last checkpoint is saved and its lock released.
#[derive(Clone, Debug)]
pub struct Stopped {
    pub path: PathBuf,
    /// Output times every star has reached, of `times`.
    pub reached: usize,
    pub times: usize,
    /// The time every star has reached, Gyr (0 before the first output time).
    pub reached_gyr: f64,
    /// Stars that went further than `reached` before the stop.
    pub further: usize,
}

/// A run whose every star reached the end: its summary (and the stars' final rows with
/// `--per-star`), its checkpoint still there and locked.
pub struct Completed {
    pub summary: RunSummary,
    rows: Option<Vec<StarRow>>,
    pending: Pending,
}

/// What [`drive`] ended with.
pub enum Outcome {
    Complete(Box<Completed>),
    Stopped(Stopped),
}

/// A new checkpointed run of `scenario` saving to `path`, or the continuation of the checkpoint
/// there when it is one of the same run (same program, resolved scenario and flags; only
/// `every_gyr` may change), so a requeued batch job that repeats its command line resumes. A
/// checkpoint of another run is refused, never overwritten; any other file is replaced only
/// when replacing is allowed (`output::overwrite`; a part or a scenario never).
pub fn start(scenario: &Scenario, path: &Path, flags: RunFlags) -> Result<Pending, DriveError> {
    if !(flags.every_gyr.is_finite() && flags.every_gyr > 0.0) {
        return Err(DriveError::Refused(format!(
            "--checkpoint-every-gyr {}: allowed: a time > 0 (Gyr of simulated time between saves)",
            flags.every_gyr
        )));
    }
    if let Some(out) = &flags.out
        && same_file(out, path)
    {
        return Err(DriveError::Refused(format!(
            "--checkpoint {}: it is the --out file; choose another name",
            path.display()
        )));
    }
    let lock = lock_checkpoint(path)?;
    let mut pending = Pending {
        path: path.to_path_buf(),
        lock,
        flags,
        state: None,
    };
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(pending);
    }
    // An existing file: continue it if it is this run's checkpoint; a checkpoint of another
    // run is never replaced; any other file only with --force (`output::overwrite`, applied
    // again by the first save's checks).
    let checkpoint = match read_checkpoint(path) {
        Ok(checkpoint) => checkpoint,
        Err(CheckpointError::Unreadable(_) | CheckpointError::NotCheckpoint { .. })
            if crate::output::overwrite::replacing_allowed() =>
        {
            return Ok(pending);
        }
        Err(e) => {
            return Err(DriveError::context(
                format!(
                    "--checkpoint {}: the file exists and is not a checkpoint this run can \
                     continue (erasure replaces an existing file only with --force, and a \
                     checkpoint never; remove it or choose another name)",
                    path.display()
                ),
                e,
            ));
        }
    };
    let differs = |what: &str| {
        DriveError::Refused(format!(
            "--checkpoint {}: it is the checkpoint of a run with another {what}; refusing to \
             continue or overwrite it (continue it with `erasure resume {}`, or choose another \
             name)",
            path.display(),
            path.display()
        ))
    };
    if checkpoint.scenario_toml != scenario.resolved_toml() {
        return Err(differs("scenario (resolved; root attribute `scenario`)"));
    }
    let (old, new) = (&checkpoint.flags, &pending.flags);
    if (&old.out, old.per_star, old.json) != (&new.out, new.per_star, new.json) {
        return Err(differs("--out, --per-star or --json"));
    }
    pending.state = Some(checkpoint.state);
    Ok(pending)
}

/// The checkpoint at `path`, locked and read, with its scenario and the run's setup, and its
/// `--out` vetted as a new run's is: ready for [`drive`] with the flags it was started with.
pub fn resume(path: &Path) -> Result<Resumed, DriveError> {
    // the lock first: a second resume of this checkpoint is refused before it reads anything
    let lock = lock_checkpoint(path)?;
    let checkpoint = read_checkpoint(path)?;
    let scenario = crate::scenario::parse(&checkpoint.scenario_toml, &checkpoint.scenario_source)
        .map_err(|e| {
        DriveError::context(format!("{}: its scenario does not load", path.display()), e)
    })?;
    if scenario.seed != checkpoint.seed {
        return Err(DriveError::Refused(format!(
            "{}: its seed attribute {} is not its scenario's seed {}",
            path.display(),
            checkpoint.seed,
            scenario.seed
        )));
    }
    let setup = crate::report::run::setup(&scenario)?;
    vet_outputs(&scenario, &setup, &checkpoint.flags)?;
    Ok(Resumed {
        scenario,
        setup,
        pending: Pending {
            path: path.to_path_buf(),
            lock,
            flags: checkpoint.flags,
            state: Some(checkpoint.state),
        },
    })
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
fn vet_outputs(scenario: &Scenario, setup: &RunSetup, flags: &RunFlags) -> Result<(), DriveError> {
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

/// The time every star of `state` has reached, Gyr (0 before the first output time).
fn reached_gyr(state: &RunState) -> f64 {
    match state.reached() {
        0 => 0.0,
        k => units::to_gyr(state.records.times[k - 1]),
    }
}

/// The memory the run holds, checked against what is available, and the checkpoint's path
/// against the largest checkpoint still to be written (module docs).
fn vet_resources(
    scenario: &Scenario,
    setup: &RunSetup,
    pending: &Pending,
    bins: usize,
    observer: &dyn Observer,
) -> Result<(), DriveError> {
    let spec = &setup.spec;
    let per_star = bytes_per_star(bins) as u64;
    // the held state, and the columns a save builds beside it (8 bytes x (21 + bins) a star)
    let needed = spec.stars * (per_star + 8 * (21 + bins as u64));
    let memory = crate::scenario::limits::available_memory();
    observer.notice(&format!(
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
    if let Some(m) = &memory
        && needed >= m.bytes
    {
        return Err(DriveError::Refused(format!(
            "--checkpoint: the run would hold {} in memory, more than the {} available (the \
             limit that binds: {}); use fewer stars, or split the run into parts \
             (`--star-range A..B --partial`), each checkpointed, or run it without --checkpoint",
            h5file::human_bytes(needed),
            h5file::human_bytes(m.bytes),
            m.source
        )));
    }
    let path = &pending.path;
    let existing = std::fs::metadata(path).ok().map(|m| m.len());
    if let Some(estimate) = checkpoint_estimate(
        spec,
        bins as u64,
        scenario,
        pending.state.as_ref(),
        existing,
    ) {
        h5file::check_output_of(path, estimate, h5file::OutputKind::Checkpoint).map_err(|e| {
            DriveError::context(
                format!(
                    "{}: every save writes a whole new checkpoint of about {} beside the old \
                     one before replacing it, so that much must be free",
                    path.display(),
                    h5file::human_bytes(estimate)
                ),
                e,
            )
        })?;
    }
    Ok(())
}

/// Save `state` to the run's checkpoint and say so.
fn save(
    scenario: &Scenario,
    pending: &Pending,
    state: &RunState,
    observer: &dyn Observer,
) -> Result<(), DriveError> {
    let path = &pending.path;
    let clock = std::time::Instant::now();
    let provenance = crate::provenance::Provenance::of(scenario);
    write_checkpoint(path, &provenance, &scenario.source, &pending.flags, state).map_err(|e| {
        DriveError::context(
            format!(
                "the checkpoint {} was not saved (the run stops; the previous checkpoint, if \
                 any, is intact)",
                path.display()
            ),
            e,
        )
    })?;
    observer.notice(&format!(
        "checkpoint saved to {}: every star at t = {:.4} Gyr ({} of {} output times); {} in \
         {:.3} s",
        path.display(),
        reached_gyr(state),
        state.reached(),
        state.records.times.len(),
        std::fs::metadata(path).map_or("?".into(), |m| h5file::human_bytes(m.len())),
        clock.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// Run `pending` from its saved state (none: from t = 0) on `threads` threads, saving after
/// every epoch, until every star reaches the end ([`Outcome::Complete`]) or the observer asks
/// to stop ([`Outcome::Stopped`], after the save of where each star got to).
pub fn drive(
    scenario: &Scenario,
    setup: &RunSetup,
    mut pending: Pending,
    threads: usize,
    observer: &dyn Observer,
) -> Result<Outcome, DriveError> {
    let spec = &setup.spec;
    let sampler = setup.sampler();
    let edges = crate::montecarlo::EncounterSampler::mass_bin_edges(&sampler).to_vec();
    vet_resources(scenario, setup, &pending, edges.len() - 1, observer)?;

    let predictions = Predictions::new(setup);
    let free = Some(predictions.free_series());
    let dynamics = setup.dynamics();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| DriveError::Threads {
            threads: threads.max(1),
            reason: e.to_string(),
        })?;
    let mut state = match pending.state.take() {
        Some(state) => {
            state.validate(spec, &edges, free).map_err(|e| {
                DriveError::Refused(format!(
                    "{}: not a usable erasure checkpoint of its scenario: {e}",
                    pending.path.display()
                ))
            })?;
            observer.notice(&format!(
                "resuming from {}: every star at t = {:.4} Gyr ({} of {} output times)",
                pending.path.display(),
                reached_gyr(&state),
                state.reached(),
                state.records.times.len()
            ));
            state
        }
        None => pool.install(|| RunState::new(spec, &dynamics, &sampler, free)),
    };
    let times = state.records.times.clone();
    let done: u64 = state.flights.iter().map(|f| f.reached as u64).sum();
    observer.begin(spec.stars * times.len() as u64, done);
    let progress = |n: u64| observer.advance(n);
    let stop = || observer.stop_requested();
    for end in epoch_ends(&times, units::from_gyr(pending.flags.every_gyr)) {
        if end <= state.reached() {
            continue;
        }
        pool.install(|| state.advance(end, &dynamics, &sampler, &stop, &progress));
        save(scenario, &pending, &state, observer)?;
        if observer.stop_requested() {
            return Ok(Outcome::Stopped(stopped(pending, &state)));
        }
    }
    // a stop after the last save: the checkpoint holds the complete run
    if observer.stop_requested() {
        return Ok(Outcome::Stopped(stopped(pending, &state)));
    }
    let (accumulator, rows) = pool.install(|| state.finish(pending.flags.per_star));
    let mut summary = summarise(setup, &predictions, &accumulator);
    summary.hybrid = sampler.diagnostics().cloned();
    Ok(Outcome::Complete(Box::new(Completed {
        summary,
        rows: pending.flags.per_star.then_some(rows),
        pending,
    })))
}

/// Where a stopped run got to, its lock released.
fn stopped(pending: Pending, state: &RunState) -> Stopped {
    let Pending { path, lock, .. } = pending;
    drop(lock);
    let reached = state.reached();
    Stopped {
        path,
        reached,
        times: state.records.times.len(),
        reached_gyr: reached_gyr(state),
        further: state.flights.iter().filter(|f| f.reached > reached).count(),
    }
}

impl Completed {
    /// The flags the run was started with.
    pub fn flags(&self) -> &RunFlags {
        &self.pending.flags
    }

    /// Write the run's `--out` file, if it has one (its path then): the file of the
    /// uninterrupted run. On failure the complete checkpoint stays, for [`resume`].
    pub fn write_outputs(&self, scenario: &Scenario) -> Result<Option<&Path>, DriveError> {
        let Some(out) = &self.pending.flags.out else {
            return Ok(None);
        };
        let path = &self.pending.path;
        crate::output::hdf5::write_run(
            out,
            &self.summary,
            self.rows.as_deref(),
            &scenario.resolved_toml(),
        )
        .map_err(|e| {
            DriveError::context(
                format!(
                    "the run is complete in the checkpoint {}: `erasure resume {}` writes the \
                     outputs again without recomputing",
                    path.display(),
                    path.display()
                ),
                e,
            )
        })?;
        Ok(Some(out))
    }

    /// Remove the checkpoint (once the outputs are written it holds nothing they do not) and
    /// release its lock; its path.
    pub fn remove_checkpoint(self) -> Result<PathBuf, DriveError> {
        let Pending { path, lock, .. } = self.pending;
        std::fs::remove_file(&path).map_err(|e| {
            DriveError::Refused(format!(
                "{}: cannot remove the checkpoint: {e}",
                path.display()
            ))
        })?;
        drop(lock);
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};

    /// 2 stars for 50 Myr at 20 output times over one mass decade: a fraction of a second.
    const TINY_RUN: &str = "seed = 7\n[subhaloes]\nmass_min_msun = 1e9\n[ensemble]\nstars = 2\nduration_gyr = 0.05\noutput_interval_myr = 2.5\n";

    /// An observer that asks to stop once the first star has advanced (when `stop_early`),
    /// as a signal arriving mid-epoch would.
    struct StopEarly {
        stop_early: bool,
        advanced: AtomicBool,
    }

    impl Observer for StopEarly {
        fn notice(&self, _: &str) {}
        fn begin(&self, _: u64, _: u64) {}
        fn advance(&self, _: u64) {
            self.advanced.store(true, Ordering::SeqCst);
        }
        fn stop_requested(&self) -> bool {
            self.stop_early && self.advanced.load(Ordering::SeqCst)
        }
    }

    fn observer(stop_early: bool) -> StopEarly {
        StopEarly {
            stop_early,
            advanced: AtomicBool::new(false),
        }
    }

    /// The summary's JSON, every number of it.
    fn numbers(summary: &RunSummary, scenario: &Scenario) -> String {
        crate::output::run_json::run_json(summary, 1, scenario.resolved_json()).to_string()
    }

    #[test]
    fn a_stopped_and_resumed_run_gives_the_bits_of_the_uninterrupted_run() {
        let scenario = crate::scenario::parse(TINY_RUN, "tiny.toml").unwrap();
        let setup = crate::report::run::setup(&scenario).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ck.h5");
        let flags = RunFlags {
            out: None,
            per_star: false,
            json: false,
            every_gyr: 0.01,
        };
        let pending = start(&scenario, &path, flags).unwrap();
        let Outcome::Stopped(stopped) =
            drive(&scenario, &setup, pending, 1, &observer(true)).unwrap()
        else {
            panic!("a stop requested after the first star did not stop the run");
        };
        assert!(
            stopped.reached < stopped.times,
            "stopped at the end: {stopped:?}"
        );
        assert!(path.exists(), "the stopped run saved no checkpoint");

        let resumed = resume(&path).unwrap();
        let outcome = drive(
            &resumed.scenario,
            &resumed.setup,
            resumed.pending,
            2,
            &observer(false),
        )
        .unwrap();
        let Outcome::Complete(completed) = outcome else {
            panic!("the resumed run stopped without being asked to");
        };
        let whole = crate::report::run::run_scenario(&setup, Some(1), false, &|| {}).unwrap();
        assert_eq!(
            numbers(&completed.summary, &scenario),
            numbers(&whole.summary, &scenario)
        );
        assert_eq!(completed.write_outputs(&scenario).unwrap(), None);
        completed.remove_checkpoint().unwrap();
        assert!(
            !path.exists(),
            "the complete run's checkpoint was not removed"
        );
    }

    #[test]
    fn a_checkpoint_of_another_scenario_is_refused_and_left_alone() {
        let scenario = crate::scenario::parse(TINY_RUN, "tiny.toml").unwrap();
        let setup = crate::report::run::setup(&scenario).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ck.h5");
        let flags = RunFlags {
            out: None,
            per_star: false,
            json: false,
            every_gyr: 0.01,
        };
        let pending = start(&scenario, &path, flags.clone()).unwrap();
        let outcome = drive(&scenario, &setup, pending, 1, &observer(true)).unwrap();
        assert!(matches!(outcome, Outcome::Stopped(_)));
        let saved = std::fs::read(&path).unwrap();
        let other = scenario.with_seed(8);
        let refused = start(&other, &path, flags)
            .err()
            .expect("another run's checkpoint");
        assert!(
            refused.to_string().contains("another scenario"),
            "{refused}"
        );
        assert_eq!(
            std::fs::read(&path).unwrap(),
            saved,
            "the checkpoint changed"
        );
    }
}
