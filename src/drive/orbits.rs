//! The orbit ensemble with checkpoints (`erasure orbits --checkpoint FILE`, `erasure resume
//! FILE`): the stars run in blocks of `every_stars`, in star order, and after each block the
//! finished stars are saved (`output::orbit_checkpoint`). A star's orbit depends only on the
//! seed and its index (`montecarlo::orbits`), so a resumed run integrates the stars not yet
//! finished and its ensemble, report and file are the uninterrupted run's bit for bit
//! (provenance's command line aside). A stop the [`Observer`] asks for leaves the stars not yet
//! started, finishes those in flight, saves, and returns how far it got.
//!
//! As `drive::checkpointed`: [`start`] continues an existing checkpoint of the same run (same
//! program, resolved scenario and flags; `every_stars` may change) and refuses a checkpoint of
//! another run; [`resume`] takes the checkpoint alone; the caller prints the complete run's
//! report, writes its `--out`, then removes the checkpoint ([`OrbitCompleted::remove_checkpoint`]).

use super::{DriveError, Observer};
use crate::montecarlo::orbits::{self, OrbitStar};
use crate::output::checkpoint::CheckpointError;
use crate::output::lock::{CheckpointLock, lock_checkpoint};
use crate::output::orbit_checkpoint::{
    OrbitFlags, estimated_size, kind_of, read_orbit_checkpoint, write_orbit_checkpoint,
};
use crate::report::orbit_ensemble::{OrbitEnsembleReport, report, spec, star_error};
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// An orbit ensemble ready to be driven: its checkpoint, locked until the run ends, its flags
/// and the stars already finished.
pub struct OrbitPending {
    path: PathBuf,
    lock: CheckpointLock,
    pub flags: OrbitFlags,
    done: Vec<OrbitStar>,
}

/// A checkpoint opened by [`resume`]: its scenario and the pending run.
pub struct OrbitResumed {
    pub scenario: Scenario,
    pub pending: OrbitPending,
}

/// How far a stopped run got; its checkpoint is saved and its lock released.
#[derive(Clone, Debug)]
pub struct OrbitStopped {
    pub path: PathBuf,
    pub done: u64,
    pub total: u64,
}

/// A run whose every star is finished: the stars (star order) and the report, the checkpoint
/// still there and locked.
pub struct OrbitCompleted {
    pub stars: Vec<OrbitStar>,
    pub report: OrbitEnsembleReport,
    pending: OrbitPending,
}

impl OrbitCompleted {
    /// The run's flags (`--out`, `--json`).
    pub fn flags(&self) -> &OrbitFlags {
        &self.pending.flags
    }

    /// Remove the checkpoint once the outputs are written (it holds nothing they do not).
    pub fn remove_checkpoint(self) -> Result<PathBuf, DriveError> {
        let OrbitPending { path, lock, .. } = self.pending;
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

/// What [`drive`] ended with.
pub enum OrbitOutcome {
    Complete(Box<OrbitCompleted>),
    Stopped(OrbitStopped),
}

/// A new orbit ensemble of `scenario` saving to `path`, or the continuation of the checkpoint
/// there when it is one of the same run.
pub fn start(
    scenario: &Scenario,
    path: &Path,
    flags: OrbitFlags,
) -> Result<OrbitPending, DriveError> {
    if flags.every_stars == 0 {
        return Err(DriveError::Refused(
            "--checkpoint-every-stars 0: allowed: at least 1 (finished stars between saves)".into(),
        ));
    }
    if let Some(out) = &flags.out
        && std::path::absolute(out).ok() == std::path::absolute(path).ok()
    {
        return Err(DriveError::Refused(format!(
            "--checkpoint {}: it is the --out file; choose another name",
            path.display()
        )));
    }
    let lock = lock_checkpoint(path)?;
    let mut pending = OrbitPending {
        path: path.to_path_buf(),
        lock,
        flags,
        done: Vec::new(),
    };
    if std::fs::symlink_metadata(path).is_err() {
        return Ok(pending);
    }
    let checkpoint = match read_orbit_checkpoint(path) {
        Ok(c) => c,
        Err(CheckpointError::Unreadable(_) | CheckpointError::NotCheckpoint { .. })
            if crate::output::overwrite::replacing_allowed()
                && kind_of(path).as_deref() != Some(crate::output::checkpoint::CHECKPOINT_KIND) =>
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
    if (&checkpoint.flags.out, checkpoint.flags.json) != (&pending.flags.out, pending.flags.json) {
        return Err(differs("--out or --json"));
    }
    pending.done = checkpoint.stars;
    Ok(pending)
}

/// The checkpoint at `path`, locked and read, with its scenario: ready for [`drive`] with the
/// flags it was started with.
pub fn resume(path: &Path) -> Result<OrbitResumed, DriveError> {
    let lock = lock_checkpoint(path)?;
    let checkpoint = read_orbit_checkpoint(path)?;
    let scenario = crate::scenario::parse(&checkpoint.scenario_toml, &checkpoint.scenario_source)
        .map_err(|e| {
        DriveError::context(format!("{}: its scenario does not load", path.display()), e)
    })?;
    if scenario.seed != checkpoint.seed || scenario.orbits.stars != checkpoint.stars_total {
        return Err(DriveError::Refused(format!(
            "{}: its seed {} and stars {} are not its scenario's ({} and {})",
            path.display(),
            checkpoint.seed,
            checkpoint.stars_total,
            scenario.seed,
            scenario.orbits.stars
        )));
    }
    if let Some(out) = &checkpoint.flags.out {
        let spec = spec(&scenario)?;
        crate::output::h5file::check_output(
            out,
            crate::output::orbit_ensemble::estimated_file_size(
                spec.stars,
                spec.output_times().len() as u64,
                scenario.resolved_toml().len() as u64,
            ),
        )?;
    }
    Ok(OrbitResumed {
        scenario,
        pending: OrbitPending {
            path: path.to_path_buf(),
            lock,
            flags: checkpoint.flags,
            done: checkpoint.stars,
        },
    })
}

/// Run `pending` to the end (or to a stop `observer` asks for) on `threads`, saving after every
/// block of `every_stars` stars and once more at the end.
pub fn drive(
    scenario: &Scenario,
    pending: OrbitPending,
    threads: usize,
    observer: &dyn Observer,
) -> Result<OrbitOutcome, DriveError> {
    let spec = spec(scenario)?;
    let total = spec.stars;
    crate::output::h5file::check_output_of(
        &pending.path,
        estimated_size(
            total,
            spec.output_times().len() as u64,
            scenario.resolved_toml().len() as u64,
        ),
        crate::output::h5file::OutputKind::Checkpoint,
    )?;
    let mut pending = pending;
    let finished: std::collections::HashSet<u64> = pending.done.iter().map(|s| s.index).collect();
    let remaining: Vec<u64> = (0..total).filter(|i| !finished.contains(i)).collect();
    if !pending.done.is_empty() {
        observer.notice(&format!(
            "orbits: continuing {}: {} of {total} stars finished",
            pending.path.display(),
            pending.done.len()
        ));
    }
    observer.begin(total, pending.done.len() as u64);
    let every = pending.flags.every_stars as usize;
    for block in remaining.chunks(every) {
        let stars = orbits::run_indices(
            &spec,
            block,
            Some(threads),
            &|| observer.advance(1),
            &|| observer.stop_requested(),
        )
        .map_err(|e| DriveError::Threads {
            threads,
            reason: e.to_string(),
        })?
        .map_err(|f| star_error(scenario, f))?;
        let stopped = stars.len() < block.len();
        pending.done.extend(stars);
        pending.done.sort_by_key(|s| s.index);
        save(scenario, &pending, total, observer)?;
        if stopped || observer.stop_requested() {
            let OrbitPending {
                path, lock, done, ..
            } = pending;
            drop(lock);
            return Ok(OrbitOutcome::Stopped(OrbitStopped {
                path,
                done: done.len() as u64,
                total,
            }));
        }
    }
    let report = report(scenario, &spec, &pending.done);
    Ok(OrbitOutcome::Complete(Box::new(OrbitCompleted {
        stars: std::mem::take(&mut pending.done),
        report,
        pending,
    })))
}

fn save(
    scenario: &Scenario,
    pending: &OrbitPending,
    total: u64,
    observer: &dyn Observer,
) -> Result<(), DriveError> {
    let provenance = crate::provenance::Provenance::of(scenario);
    write_orbit_checkpoint(
        &pending.path,
        &provenance,
        &scenario.source,
        &pending.flags,
        total,
        &pending.done,
    )
    .map_err(|e| {
        DriveError::context(
            format!(
                "the checkpoint {} was not saved (the run stops; the previous checkpoint, if \
                 any, is intact)",
                pending.path.display()
            ),
            e,
        )
    })?;
    observer.notice(&format!(
        "checkpoint saved to {}: {} of {total} stars finished",
        pending.path.display(),
        pending.done.len()
    ));
    Ok(())
}
