//! MPI ensembles and scans ("Scans" below), built only with
//! `--features mpi`: `mpirun -n K erasure run ...` splits the stars 0..N of the run into K
//! contiguous ranges, rank r running the stars [floor(r N / K), floor((r + 1) N / K)) (each
//! star's random stream is the one it has in one process: `rng` draws it from (seed, star
//! index) alone), and rank 0 merges the K accumulators in rank order, which is star order, into
//! the accumulator of the whole run.
//!
//! Bit-identity. The accumulators hold exact sums and integer counts
//! (`montecarlo::accumulate`), so the merge of the K adjacent ranges is, bit for bit, the
//! accumulator one process builds over 0..N; the `--per-star` rows are concatenated in rank
//! order, which is star order. Rank 0 then computes the summary with the same predictions and
//! sampler diagnostics as `report::run::run_scenario`, and `commands::run` renders and writes it
//! exactly as in one process: the table, the JSON and the HDF5 file are those of a
//! single-process run with the same `--threads`, provenance's command line aside. Nothing about
//! the ranks reaches the output; rank 0 says on stderr that K ranks ran.
//!
//! Transport: each rank r > 0 sends rank 0 one message, its `Result<(accumulator, rows),
//! message>` as postcard bytes (floats as their 8 bytes, so exact; NaN too, which JSON could not
//! carry); rank 0 receives them in rank order and merges them as they arrive. A message is at
//! most i32::MAX bytes (MPI's count): a larger share (`--per-star` with ~2e7 stars a rank)
//! becomes an error naming the fix rather than a failed send.
//!
//! Output: the other ranks print nothing. Their stdout and stderr go to /dev/null from
//! [`Ranks::start`] on (so a notice such as a capped `--threads` is said once, by rank 0);
//! their stderr comes back if they fail before their share is sent (see below) or panic.
//!
//! Failures never leave a rank waiting, and an error is said once. Scenario validation runs on
//! every rank identically before any work. A rank that fails before the work (a bad scenario,
//! a refused flag: usually every rank, identically) does not print at once: `main` first asks
//! [`report_error`], which agrees with the other ranks through two all-reductions (the lowest
//! failed rank, the number failed); the ranks that did not fail take part in the same two at
//! the start of the work ([`Ranks::run_scenario`], [`Ranks::run_scan`]), learn that one
//! failed, and stop with [`Quiet`]. Only the lowest failed rank prints its error, after a
//! notice saying how many of the K ranks failed; every other rank waits for it in a barrier
//! before it finalises and exits (`mpirun` ends the job when one rank exits non-zero, which
//! could cut the message short). A failure inside the work (any rank) is sent to rank 0 in
//! place of the share, and rank 0 receives every rank's message before it reports the first
//! failure as "MPI rank r of K: ...", so every rank reaches `MPI_Finalize`.
//! A panic on any rank (a bug) ends the whole job with `MPI_Abort` after its message, since the
//! other ranks may be waiting for this one.
//!
//! Threads: `--threads` applies per rank. Its default under K > 1 ranks is the cores this rank
//! may use (rayon's default: the affinity mask, which `mpirun` narrows when it binds ranks to
//! cores) divided by the ranks on this node (`MPI_Comm_split_type` SHARED), at least 1: the ranks
//! of a node never oversubscribe its cores by default.
//!
//! Without `mpirun` (a singleton, size 1) and under `mpirun -n 1` the run is the one-process
//! run, through the same code (`report::run::run_scenario`) as in a build without MPI. A
//! job-array part (`--star-range`, `--partial`) is a one-process thing: refused under K > 1
//! ranks, where the ranks split the stars themselves.
//!
//! Scans (`mpirun -n K erasure scan ...`, [`Ranks::run_scan`]). Every rank
//! plans the whole scan (every point validated, as in one process: a bad value fails on every
//! rank before the work, as above), then runs the points whose index i has i mod K = r
//! ([`Ranks::points_of`]), one after another, each whole on its `--threads` (a point is never
//! split over ranks). Round-robin rather than contiguous blocks: the points are in row-major
//! order, the last axis fastest (`report::scan`), so a block of consecutive points shares the
//! values of the slow axes, and a costly value of the slowest axis (more stars, a longer
//! duration, a denser population) would load one rank with all its points; dealt round-robin,
//! every axis's values spread over the ranks. The dealing cannot change a bit: rank 0 puts every
//! result back at its index (stars, whose accumulators merge in star order, need contiguous
//! ranges; points do not).
//!
//! What crosses ranks for a scan: each rank r > 0 sends rank 0 one message (the transport
//! above), its points' `report::scan::PointShare`s in point order: the index, the analytic
//! erasure mass and the point's ensemble accumulator (exact sums and counts, of a size set by
//! the output times and mass bins, not by the stars). Rank 0 rebuilds each point's summary from
//! its accumulator (`ScanPlan::point_result`: the predictions and the sampler's diagnostics
//! computed again from the point's setup, which every rank has, as `erasure merge` does), the
//! bits it would have computed running the point itself; so the table, the JSON and the HDF5
//! file are the one-process scan's, provenance's command line aside. Rank 0 runs its own points
//! as the one-process scan does (a notice as each ends); the other ranks' hybrid-sampler
//! warnings are said by rank 0 as their points arrive. A failed point ends its rank's share
//! (its later points are not run) and its error, with its causes, travels in place of the
//! share; rank 0 hears from every rank, then reports the first failure in rank order ("MPI
//! rank r of K: scan point ..."), writes no file and exits non-zero, as do the job's `mpirun`.
//!
//! For other commands: [`Ranks::start`], [`Ranks::share`] of the items and [`Ranks::gather`] of
//! any serde value give the same pattern. Under K > 1 ranks every path out of a command that
//! started the ranks goes through [`Ranks::gather`] (as [`Ranks::run_scenario`] and
//! [`Ranks::run_scan`] do) or fails: a [`Ranks`] dropped before it is taken for a failure
//! before the work (its universe kept for [`report_error`]), so a new early `Ok` return under
//! MPI (a resumed checkpoint, say) must gather first.

use super::common::{RunRequest, default_threads, hybrid_warning};
use crate::montecarlo::ensemble::StarRow;
use crate::montecarlo::summary::{self, Predictions, RunSetup};
use crate::report::run::RunOutput;
use crate::report::scan::{PointResult, PointShare, ScanError, ScanPlan};
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::mem::ManuallyDrop;
use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicI32, Ordering};

/// The MPI universe of a rank that failed before the work, kept for [`report_error`] (which
/// agrees with the other ranks).
static FAILED_EARLY: Mutex<Option<Universe>> = Mutex::new(None);

/// The MPI universe of the rank that prints the error, kept until it has
/// ([`finalize_after_report`]: the barrier the other ranks wait in, then `MPI_Finalize`).
static PRINTING: Mutex<Option<Universe>> = Mutex::new(None);

/// Put `universe` into `slot`.
fn keep(slot: &Mutex<Option<Universe>>, universe: Universe) {
    *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(universe);
}

/// Take the universe out of `slot`.
fn take(slot: &Mutex<Option<Universe>>) -> Option<Universe> {
    slot.lock().unwrap_or_else(|e| e.into_inner()).take()
}

/// How a [`Ranks`] ends when dropped.
#[derive(Clone, Copy, PartialEq)]
enum Ending {
    /// Still before the point where every rank reaches `MPI_Finalize`: a failure, for
    /// [`report_error`] to agree on.
    Early,
    /// Every rank reaches `MPI_Finalize`: finalise now.
    Finalize,
    /// This rank prints the error the ranks agreed on, then finalises.
    PrintThenFinalize,
}

/// A silenced rank's original stderr (-1: not silenced), for its error or panic message.
static SAVED_STDERR: AtomicI32 = AtomicI32::new(-1);

/// The error of a rank that did not fail itself but stops because another rank failed before
/// the work: `main` prints nothing for it ([`report_error`]), the failed rank speaks.
#[derive(Debug, thiserror::Error)]
#[error("another MPI rank failed before the run (its error is printed by that rank)")]
pub struct Quiet;

/// This process's place among the ranks of `MPI_COMM_WORLD`, from [`Ranks::start`] until drop
/// (which calls `MPI_Finalize` once every rank is sure to reach it; see the module docs).
pub struct Ranks {
    universe: ManuallyDrop<Universe>,
    world: SimpleCommunicator,
    rank: usize,
    size: usize,
    /// Ranks on this node (sharing its memory).
    local: usize,
    ending: Ending,
}

impl Ranks {
    /// Initialise MPI (funneled: rayon's threads never call MPI) and silence the ranks > 0.
    fn init() -> anyhow::Result<Self> {
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)
            .ok_or_else(|| anyhow::anyhow!("MPI was already initialised in this process"))?;
        let world = universe.world();
        let rank = usize::try_from(world.rank()).expect("an MPI rank is >= 0");
        let size = usize::try_from(world.size()).expect("an MPI size is >= 1");
        let local =
            usize::try_from(world.split_shared(world.rank()).size()).expect("an MPI size is >= 1");
        if rank > 0 {
            silence();
        }
        if size > 1 {
            abort_on_panic();
        }
        Ok(Self {
            universe: ManuallyDrop::new(universe),
            world,
            rank,
            size,
            local,
            ending: Ending::Early,
        })
    }

    /// [`Ranks::init`] for a command's `request` (`erasure run`, `erasure scan`): refuse a
    /// job-array part and a checkpoint under K > 1 ranks and set the per-rank default of
    /// `--threads` (module docs). The default is found without starting rayon's global pool
    /// (`common::default_threads`), whose refused thread would be a panic rather than an error.
    pub fn start(request: &mut RunRequest) -> anyhow::Result<Self> {
        let ranks = Self::init()?;
        if ranks.size > 1 {
            anyhow::ensure!(
                !request.part,
                "--star-range/--partial: a job-array part is one process; under mpirun with {} \
                 ranks leave them out (the ranks split the stars themselves) or run the part \
                 without mpirun",
                ranks.size
            );
            // Every rank would hold, and save, the whole run state into the one file.
            anyhow::ensure!(
                !request.checkpoint,
                "--checkpoint: a checkpointed run is one process (its state is every star's); \
                 under mpirun with {} ranks leave it out, or checkpoint a run without mpirun",
                ranks.size
            );
            if request.threads.is_none() {
                request.threads = Some((default_threads() / ranks.local).max(1) as u64);
            }
        }
        Ok(ranks)
    }

    /// The points of an `n`-point scan that `rank` of `size` runs: round-robin, the points i
    /// with i mod K = r, in increasing order (module docs say why not contiguous blocks).
    pub fn points_of(rank: usize, size: usize, n: usize) -> Vec<usize> {
        (rank..n).step_by(size).collect()
    }

    /// The contiguous share of `n` items (stars, scan points) that `rank` runs: [r n / K,
    /// (r + 1) n / K). The shares of ranks 0..K tile 0..n in order and differ by at most one.
    pub fn share_of(rank: usize, size: usize, n: u64) -> Range<u64> {
        let edge = |r: usize| (u128::from(n) * r as u128 / size as u128) as u64;
        edge(rank)..edge(rank + 1)
    }

    /// This rank's share of `n` items ([`Ranks::share_of`]).
    pub fn share(&self, n: u64) -> Range<u64> {
        Self::share_of(self.rank, self.size, n)
    }

    /// Every rank's `local`, handed to `merge` on rank 0 in rank order (rank 0's own first) as
    /// each arrives, so rank 0 never holds more than one undecoded message; `Ok(true)` on rank
    /// 0, `Ok(false)` on the others once theirs is sent. A rank's `Err` (a failure in its work)
    /// travels in place of its value; rank 0 receives all the messages before it returns the
    /// first failure (an `Err` or a failed `merge`) as "MPI rank r of K: ...", so no rank is
    /// left waiting. Called once by every rank.
    pub fn gather<T: Serialize + DeserializeOwned>(
        &mut self,
        local: Result<T, String>,
        mut merge: impl FnMut(usize, T) -> anyhow::Result<()>,
    ) -> anyhow::Result<bool> {
        let size = self.size;
        if self.rank > 0 {
            let bytes = encode(&local).and_then(|bytes| {
                if bytes.len() > i32::MAX as usize {
                    encode(&Err::<T, String>(format!(
                        "its share is {:.2} GiB, over MPI's largest message (2 GiB): run with \
                         more ranks",
                        bytes.len() as f64 / (1u64 << 30) as f64
                    )))
                } else {
                    Ok(bytes)
                }
            });
            // A value that does not encode (cannot happen for plain data) still sends a message.
            let bytes = bytes.unwrap_or_else(|e| {
                encode(&Err::<T, String>(format!("cannot encode its share: {e}")))
                    .expect("a string encodes")
            });
            self.world.process_at_rank(0).send(&bytes[..]);
            self.finish();
            return Ok(false);
        }
        let mut first_error: Option<anyhow::Error> = None;
        let mut take = |r: usize, value: Result<T, String>, first_error: &mut Option<_>| {
            if first_error.is_some() {
                return;
            }
            let result = value.map_err(anyhow::Error::msg).and_then(|v| merge(r, v));
            if let Err(e) = result {
                *first_error = Some(e.context(format!("MPI rank {r} of {size}")));
            }
        };
        take(0, local, &mut first_error);
        for r in 1..size {
            let (bytes, _) = self.world.process_at_rank(r as i32).receive_vec::<u8>();
            let value = postcard::from_bytes::<Result<T, String>>(&bytes)
                .unwrap_or_else(|e| Err(format!("its message does not decode: {e}")));
            take(r, value, &mut first_error);
        }
        self.finish();
        first_error.map_or(Ok(true), Err)
    }

    /// The run of `setup` over the ranks (module docs): every rank runs its share of the stars,
    /// rank 0 merges them. `Some(output)` on rank 0, as `report::run::run_scenario` gives it
    /// in one process; `None` on the other ranks, which then stop quietly.
    pub fn run_scenario(
        &mut self,
        scenario: &crate::scenario::Scenario,
        setup: &RunSetup,
        threads: usize,
        per_star: bool,
        progress: &(dyn Fn() + Sync),
    ) -> anyhow::Result<Option<RunOutput>> {
        let mut fingerprint = scenario.resolved_toml().into_bytes();
        fingerprint.push(u8::from(per_star));
        self.agree_all_started(&fingerprint, "runs (resolved scenario or --per-star)")?;
        if self.size == 1 {
            // One rank (no mpirun, or `mpirun -n 1`): the one-process run itself.
            let output =
                crate::report::run::run_scenario(setup, Some(threads), per_star, progress)?;
            return Ok(Some(output));
        }
        let stars = setup.spec.stars;
        let range = self.share(stars);
        if self.rank == 0 && self.size > 1 {
            crate::output::stdout::notice(&format!(
                "MPI: {} ranks ({} on this node; --threads {threads} on rank 0); {stars} stars \
                 split into {} contiguous ranges (rank 0: stars {}..{}), merged in star order: \
                 the output is the one-process run's",
                self.size, self.local, self.size, range.start, range.end
            ));
        }
        // As report::run::run_scenario, on this rank's stars.
        let predictions = Predictions::new(setup);
        let sampler = setup.sampler();
        let local = summary::run_sampled(
            setup,
            &predictions,
            &sampler,
            range,
            Some(threads),
            per_star,
            progress,
        )
        .map_err(|e| format!("cannot start its {threads} worker threads: {e}"));
        let mut merged: Option<(
            crate::montecarlo::accumulate::EnsembleAccumulator,
            Vec<StarRow>,
        )> = None;
        let root = self.gather(local, |_, (accumulator, rows)| {
            match &mut merged {
                None => merged = Some((accumulator, rows)),
                Some((all, all_rows)) => {
                    all.merge(&accumulator)?;
                    all_rows.extend(rows);
                }
            }
            Ok(())
        })?;
        if !root {
            return Ok(None);
        }
        let (accumulator, rows) = merged.expect("rank 0 merged its own share at least");
        anyhow::ensure!(
            accumulator.stars == (0..stars),
            "the merged ranks cover the stars {:?}, not 0..{stars}",
            accumulator.stars
        );
        let mut summary = summary::summarise(setup, &predictions, &accumulator);
        summary.hybrid = sampler.diagnostics().cloned();
        Ok(Some(RunOutput {
            accumulator,
            stars: per_star.then_some(rows),
            summary,
        }))
    }

    /// The scan `plan` over the ranks (module docs): every rank runs its points (round-robin,
    /// [`Ranks::points_of`]) on `threads` threads, rank 0 with `run_own` (whole results), the
    /// others with `run_shares` (what crosses ranks); rank 0 rebuilds the other ranks' points
    /// (`ScanPlan::point_result`) as their messages arrive. `Some(results in point order)` on
    /// rank 0, as the one-process scan has them; `None` on the other ranks, which then stop
    /// quietly. A failed point ends that rank's share; its error reaches rank 0, which reports
    /// the first one after it has heard from every rank.
    pub fn run_scan(
        &mut self,
        plan: &ScanPlan,
        threads: usize,
        run_own: impl FnOnce(&[usize]) -> Result<Vec<PointResult>, ScanError>,
        run_shares: impl FnOnce(&[usize]) -> Result<Vec<PointShare>, ScanError>,
    ) -> anyhow::Result<Option<Vec<PointResult>>> {
        let mut fingerprint = Vec::new();
        for point in &plan.points {
            fingerprint.extend(point.scenario.resolved_toml().into_bytes());
            fingerprint.push(0); // no TOML holds a NUL: the points stay apart
        }
        self.agree_all_started(&fingerprint, "scans (the points' resolved scenarios)")?;
        let n = plan.len();
        if self.size == 1 {
            // One rank (no mpirun, or `mpirun -n 1`): the one-process scan itself.
            return Ok(Some(run_own(&(0..n).collect::<Vec<_>>())?));
        }
        let mine = Self::points_of(self.rank, self.size, n);
        // The error text with its causes, as `main` prints them, for the message to rank 0.
        let text = |e: ScanError| format!("{:#}", anyhow::Error::from(e));
        if self.rank > 0 {
            let local = run_shares(&mine).map_err(text);
            self.gather(local, |_, _: Vec<PointShare>| Ok(()))?;
            return Ok(None);
        }
        crate::output::stdout::notice(&format!(
            "MPI: {} ranks ({} on this node; --threads {threads} on rank 0); {n} points dealt \
             round-robin (the point of index i on rank i mod {}; {} on rank 0), gathered in \
             point order: the output is the one-process scan's",
            self.size,
            self.local,
            self.size,
            mine.len()
        ));
        let mut slots: Vec<Option<PointResult>> = (0..n).map(|_| None).collect();
        let local = run_own(&mine).map(|results| {
            for (i, result) in mine.iter().zip(results) {
                slots[*i] = Some(result);
            }
            Vec::<PointShare>::new()
        });
        let size = self.size;
        self.gather(local.map_err(text), |r, shares| {
            let expected = Self::points_of(r, size, n);
            let got: Vec<usize> = shares.iter().map(|s| s.index).collect();
            if r > 0 {
                anyhow::ensure!(
                    got == expected,
                    "it sent the points {got:?}, not its share {expected:?}"
                );
            }
            for share in shares {
                let i = share.index;
                let result = plan.point_result(share).map_err(anyhow::Error::msg)?;
                // Said here for the points of other ranks (silenced), as rank 0 says its own.
                hybrid_warning(&result.summary);
                slots[i] = Some(result);
            }
            Ok(())
        })?;
        let results: Option<Vec<PointResult>> = slots.into_iter().collect();
        results
            .map(Some)
            .ok_or_else(|| anyhow::anyhow!("the ranks' points do not cover the scan's {n} points"))
    }

    /// Did every rank reach the work, with the same run? First the counterpart of the two
    /// all-reductions in [`report_error`] (module docs; this rank contributes "not failed"),
    /// then the least and greatest CRC-32 of `fingerprint` (for a run, its resolved scenario and
    /// `--per-star`; for a scan, every point's resolved scenario) over the ranks (ranks given
    /// different runs, as an MPMD `mpirun ... : ...` can, would merge into no run; `what` names
    /// them in the error). Either way every rank learns the same and stops: [`Quiet`], or on
    /// rank 0 the error, said once.
    fn agree_all_started(&mut self, fingerprint: &[u8], what: &str) -> anyhow::Result<()> {
        if self.size == 1 {
            return Ok(());
        }
        let (_, failed) = failure_census(&self.world, None);
        if failed > 0 {
            self.world.barrier(); // until the failed rank has printed its error
            self.finish();
            return Err(Quiet.into());
        }
        let crc = i64::from(crc32fast::hash(fingerprint));
        let (mut least, mut greatest) = (0i64, 0i64);
        let op = mpi::collective::SystemOperation::min();
        self.world.all_reduce_into(&crc, &mut least, op);
        let op = mpi::collective::SystemOperation::max();
        self.world.all_reduce_into(&crc, &mut greatest, op);
        if least != greatest {
            if self.rank > 0 {
                self.world.barrier(); // until rank 0 has printed the error
                self.finish();
                return Err(Quiet.into());
            }
            self.ending = Ending::PrintThenFinalize;
            anyhow::bail!(
                "the {} MPI ranks were given different {what}: give every rank the same arguments",
                self.size
            );
        }
        Ok(())
    }

    /// From here every rank reaches `MPI_Finalize`: dropping `self` finalises.
    fn finish(&mut self) {
        self.ending = Ending::Finalize;
    }
}

impl Drop for Ranks {
    fn drop(&mut self) {
        // SAFETY: `universe` is taken once, here, and never used after.
        let universe = unsafe { ManuallyDrop::take(&mut self.universe) };
        match self.ending {
            _ if self.size == 1 => drop(universe), // MPI_Finalize
            Ending::Finalize => drop(universe),
            Ending::PrintThenFinalize => keep(&PRINTING, universe),
            Ending::Early => {
                restore_stderr();
                keep(&FAILED_EARLY, universe);
            }
        }
    }
}

/// The lowest failed rank (`size` if none) and the number of failed ranks: two
/// all-reductions, called once by every rank, failed (`Some(rank)`) or not (`None`).
fn failure_census(world: &SimpleCommunicator, failed: Option<i32>) -> (i32, i32) {
    let mut lowest = 0;
    world.all_reduce_into(
        &failed.unwrap_or(world.size()),
        &mut lowest,
        mpi::collective::SystemOperation::min(),
    );
    let mut count = 0;
    world.all_reduce_into(
        &i32::from(failed.is_some()),
        &mut count,
        mpi::collective::SystemOperation::sum(),
    );
    (lowest, count)
}

/// Called by `main` with a command's error before it prints it: should this process print it?
/// Under MPI, a rank that failed before the work agrees with the others (module docs) and
/// prints only if it is the lowest failed rank, after a notice of how many failed; [`Quiet`]
/// is never printed. Everything else (no MPI, one rank, a failure after the work) prints.
/// `main` calls [`finalize_after_report`] once it has printed.
pub fn report_error(error: &anyhow::Error) -> bool {
    if error.is::<Quiet>() {
        return false;
    }
    let Some(universe) = take(&FAILED_EARLY) else {
        return true;
    };
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size());
    let (lowest, count) = failure_census(&world, Some(rank));
    if rank != lowest {
        world.barrier(); // until the lowest failed rank has printed its error
        drop(universe); // MPI_Finalize
        return false;
    }
    crate::output::stdout::notice(&format!(
        "MPI: {count} of {size} ranks failed before the run; the error of rank {rank}:"
    ));
    keep(&PRINTING, universe);
    true
}

/// After `main` has printed the error of [`report_error`]: release the other ranks from their
/// barrier and finalise MPI (nothing if this rank was not the one printing).
pub fn finalize_after_report() {
    if let Some(universe) = take(&PRINTING) {
        universe.world().barrier();
        drop(universe); // MPI_Finalize
    }
}

/// Under K > 1 ranks, a panic (after its message, on the original stderr) calls `MPI_Abort`:
/// the other ranks may be waiting for this one.
fn abort_on_panic() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore_stderr();
        previous(info);
        if mpi::is_initialized() && !mpi::is_finalized() {
            SimpleCommunicator::world().abort(101);
        }
    }));
}

fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    postcard::to_stdvec(value).map_err(|e| e.to_string())
}

/// Point stdout and stderr at /dev/null, keeping a close-on-exec duplicate of the old stderr
/// in [`SAVED_STDERR`].
fn silence() {
    // SAFETY: plain descriptor calls on a NUL-terminated path; a failure leaves the descriptor
    // as it was (the rank then prints, which is harmless).
    unsafe {
        let saved = libc::fcntl(2, libc::F_DUPFD_CLOEXEC, 3);
        let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY | libc::O_CLOEXEC);
        if saved >= 0 && null >= 0 {
            SAVED_STDERR.store(saved, Ordering::SeqCst);
            libc::dup2(null, 1);
            libc::dup2(null, 2);
        }
        if null >= 0 {
            libc::close(null);
        }
    }
}

/// Give a silenced rank its stderr back (nothing if it was not silenced).
fn restore_stderr() {
    let saved = SAVED_STDERR.load(Ordering::SeqCst);
    if saved >= 0 {
        // SAFETY: `saved` is the duplicate of the original stderr made by `silence`.
        unsafe {
            libc::dup2(saved, 2);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Ranks;

    #[test]
    fn shares_tile_the_items_in_order() {
        for n in [0u64, 1, 2, 3, 7, 10, 1000, u64::MAX] {
            for size in 1..=5usize {
                let shares: Vec<_> = (0..size).map(|r| Ranks::share_of(r, size, n)).collect();
                assert_eq!(shares[0].start, 0);
                assert_eq!(shares[size - 1].end, n);
                for w in shares.windows(2) {
                    assert_eq!(w[0].end, w[1].start, "n {n}, size {size}");
                }
                let lens: Vec<u64> = shares.iter().map(|s| s.end - s.start).collect();
                let (lo, hi) = (lens.iter().min().unwrap(), lens.iter().max().unwrap());
                assert!(hi - lo <= 1, "n {n}, size {size}: {lens:?}");
            }
        }
    }
}
