//! What the commands share, so that no command imports another: the progress bars, the thread
//! count, the hybrid sampler's warning, the run summary as `erasure run` prints it (table or
//! JSON), the arguments MPI needs ([`RunRequest`]) and the command-line side of the
//! checkpointed run (`erasure run --checkpoint` and `erasure resume`: signals, the bar,
//! printing; the run itself is the library's `drive::checkpointed`).

use crate::drive::Observer;
use crate::drive::checkpointed::{self, Outcome, Pending, Stopped};
use crate::montecarlo::summary::{RunSetup, RunSummary};
use crate::output::h5file;
use crate::output::run_json::run_json;
use crate::output::stdout::{emit, notice};
use crate::scenario::Scenario;
use std::io::IsTerminal;

/// What a progress bar counts: the stars of a run, or the stars of one point of a scan.
#[derive(Clone, Copy)]
pub enum Counted {
    Stars,
    /// The point of index `point` (from 0) of a scan of `count` points.
    ScanPoint {
        point: usize,
        count: usize,
    },
}

/// A progress bar of `stars` stars on stderr when it is a terminal.
pub fn progress_bar(stars: u64, counted: Counted) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(stars),
        indicatif::ProgressDrawTarget::stderr(),
    );
    let what = match counted {
        Counted::Stars => "stars",
        Counted::ScanPoint { point, count } => {
            bar.set_prefix(format!("{}/{count}", point + 1));
            "point {prefix} stars"
        }
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{spinner}} {what} {{pos}}/{{len}} [{{elapsed_precise}} < {{eta_precise}}] {{wide_bar}}"
        ))
        .expect("a valid template"),
    );
    Some(bar)
}

/// A plain progress bar of `total` items named `what` ("flybys", "points") on stderr when it is a
/// terminal (results go to stdout): the orbit commands' bar, which has no elapsed time.
pub fn count_bar(total: u64, what: &str) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let pb = indicatif::ProgressBar::with_draw_target(
            Some(total),
            indicatif::ProgressDrawTarget::stderr(),
        );
        pb.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {what}, eta {{eta}}"
            ))
            .expect("valid template"),
        );
        pb
    })
}

/// One step of `bar`, if there is one: the progress callback of a run.
pub fn tick(bar: &Option<indicatif::ProgressBar>) {
    if let Some(b) = bar {
        b.inc(1);
    }
}

/// Clear `bar`, if there is one, once its work is done.
pub fn clear(bar: &Option<indicatif::ProgressBar>) {
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// `--threads` (default: rayon's, the machine's cores), capped at the cores this process may
/// use (`std::thread::available_parallelism`) with a notice: more threads than cores only
/// slow the run (10000 threads turned a 3 s run into 133 s).
pub fn capped_threads(requested: Option<u64>) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match requested {
        None => default_threads().clamp(1, cores),
        Some(n) if n > cores as u64 => {
            notice(&format!(
                "--threads {n} is more than the {cores} cores available to this process; using {cores}"
            ));
            cores
        }
        Some(n) => n as usize,
    }
}

/// rayon's default thread count (RAYON_NUM_THREADS, else the cores this process may use),
/// found without starting rayon's global pool: that would spawn its threads here, and a
/// refused thread there is a panic, where the run's own pool reports it as an error saying
/// what to try.
pub fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
}

/// The hybrid sampler's warning on stderr when its fourth-cumulant bound fails.
pub fn hybrid_warning(summary: &RunSummary) {
    if let Some(h) = summary.hybrid.as_ref().filter(|h| !h.kurtosis_ok) {
        notice(&format!(
            "warning: hybrid sampler: the fourth cumulant of the weak sums changes the escape rate by {:.1e} (> {:.0e}); lower [ensemble] weak_kick_limit ({})",
            h.escape_rate_correction, h.escape_rate_correction_bound, h.weak_kick_limit
        ));
    }
}

/// The run's summary as `erasure run --json` prints it, as one value: `output::run_json` with
/// the scenario's resonance provenance, its response table's source and the output's
/// provenance. `threads` is shown as
/// given (it changes no other number).
pub fn run_value(
    summary: &RunSummary,
    scenario: &Scenario,
    threads: usize,
) -> anyhow::Result<serde_json::Value> {
    let mut value = run_json(summary, threads, scenario.resolved_json());
    value["resonance_provenance"] = scenario.resonance_provenance().into();
    // The calibrated kicks' table (null with the impulse): shipped or a file, and the commit
    // and seed it was measured with.
    value["response_table"] =
        serde_json::to_value(scenario.response_table.as_ref().map(|t| &t.source))?;
    value["provenance"] = serde_json::to_value(crate::provenance::Provenance::of(scenario))?;
    Ok(value)
}

/// A JSON value as the commands print it: pretty, with a final newline.
pub fn json_text(value: &serde_json::Value) -> anyhow::Result<String> {
    Ok(format!("{}\n", serde_json::to_string_pretty(value)?))
}

/// The run's summary as `erasure run` prints it (`erasure merge` and `erasure resume` print the
/// same): the table (`output::run_table`), or with `json` one JSON object ([`run_value`]).
pub fn render(
    summary: &RunSummary,
    scenario: &Scenario,
    threads: usize,
    json: bool,
) -> anyhow::Result<String> {
    if json {
        json_text(&run_value(summary, scenario, threads)?)
    } else {
        Ok(crate::output::run_table::run_text(
            summary, scenario, threads,
        ))
    }
}

/// What `commands::mpi` needs of a command's arguments: `--threads`, whose per-rank default it
/// sets under several ranks, and the one-process flags it refuses there. `erasure run` and
/// `erasure scan` make one from their arguments and take `threads` back.
#[cfg(feature = "mpi")]
#[derive(Clone, Debug)]
pub struct RunRequest {
    pub threads: Option<u64>,
    /// `--star-range`/`--partial` given: a job-array part.
    pub part: bool,
    /// `--checkpoint` given.
    pub checkpoint: bool,
}

/// The command line's side of a library drive (`drive::Observer`): notices on stderr, a bar of
/// stars on a terminal, and a stop once a deferred signal has arrived
/// (`output::h5file::defer_termination_signals`).
#[derive(Default)]
pub struct Terminal {
    /// Set once, when the drive begins (a lock-free read for every star's progress).
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl Terminal {
    /// The bar the drive began, if it began one on a terminal.
    pub fn into_bar(self) -> Option<indicatif::ProgressBar> {
        self.bar.into_inner()
    }
}

impl Observer for Terminal {
    fn notice(&self, text: &str) {
        notice(text);
    }

    fn begin(&self, total: u64, done: u64) {
        if let Some(bar) = progress_bar(total, Counted::Stars) {
            bar.set_position(done);
            // a drive begins once; a second begin keeps the first bar
            let _ = self.bar.set(bar);
        }
    }

    fn advance(&self, units: u64) {
        if let Some(bar) = self.bar.get() {
            bar.inc(units);
        }
    }

    fn stop_requested(&self) -> bool {
        h5file::pending_signal().is_some()
    }
}

/// Drive the checkpointed run `pending` (`erasure run --checkpoint`, `erasure resume`) and
/// print it: a signal stops it at the next star with a final checkpoint and ends the process
/// with that signal (a second ends it at once: `output::h5file::defer_termination_signals`);
/// a complete run prints its table (or, with `json`, its JSON), writes its `--out` and removes
/// the checkpoint.
pub fn drive_checkpointed(
    scenario: &Scenario,
    setup: &RunSetup,
    pending: Pending,
    threads: usize,
    json: bool,
) -> anyhow::Result<()> {
    // from here a signal stops the run at the next star and saves it
    h5file::defer_termination_signals();
    let terminal = Terminal::default();
    let outcome = checkpointed::drive(scenario, setup, pending, threads, &terminal)?;
    let bar = terminal.into_bar();
    let completed = match outcome {
        Outcome::Stopped(stopped) => {
            if let Some(b) = &bar {
                b.abandon();
            }
            let signal = h5file::pending_signal().unwrap_or(libc::SIGTERM);
            end_by_signal(signal, &stopped);
        }
        Outcome::Complete(completed) => completed,
    };
    clear(&bar);
    hybrid_warning(&completed.summary);
    emit(&render(&completed.summary, scenario, threads, json)?)?;
    if let Some(out) = completed.write_outputs(scenario)?
        && !json
    {
        emit(&format!("written: {}\n", out.display()))?;
    }
    let path = completed.remove_checkpoint()?;
    notice(&format!(
        "run complete: checkpoint {} removed",
        path.display()
    ));
    Ok(())
}

/// Say where the run stopped and end the process with `signal` (its default action, as an
/// uncheckpointed run would end), after the checkpoint was saved.
fn end_by_signal(signal: i32, stopped: &Stopped) -> ! {
    let path = stopped.path.display();
    notice(&format!(
        "interrupted by {}: checkpoint written to {path} (every star at t = {:.4} Gyr, {} of {} \
         output times; {} stars further); continue with `erasure resume {path}`",
        signal_name(signal),
        stopped.reached_gyr,
        stopped.reached,
        stopped.times,
        stopped.further,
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

/// Drive the orbit ensemble with checkpoints `pending` (`erasure orbits --checkpoint`, `erasure
/// resume` of an orbit checkpoint) and print it, as [`drive_checkpointed`] does a run: a
/// signal stops it once the stars in flight finish, with a final checkpoint, and ends the
/// process with that signal; a complete run prints its table (or, with `json`, its JSON),
/// writes its `--out` and removes the checkpoint.
pub fn drive_orbits(
    scenario: &Scenario,
    pending: crate::drive::orbits::OrbitPending,
    threads: usize,
    json: bool,
) -> anyhow::Result<()> {
    use crate::drive::orbits::OrbitOutcome;
    h5file::defer_termination_signals();
    let terminal = Terminal::default();
    let outcome = crate::drive::orbits::drive(scenario, pending, threads, &terminal)?;
    let bar = terminal.into_bar();
    let completed = match outcome {
        OrbitOutcome::Stopped(stopped) => {
            if let Some(b) = &bar {
                b.abandon();
            }
            let signal = h5file::pending_signal().unwrap_or(libc::SIGTERM);
            let path = stopped.path.display();
            notice(&format!(
                "interrupted by {}: checkpoint written to {path} ({} of {} stars finished); \
                 continue with `erasure resume {path}`",
                signal_name(signal),
                stopped.done,
                stopped.total
            ));
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
        OrbitOutcome::Complete(completed) => completed,
    };
    clear(&bar);
    let provenance = crate::provenance::Provenance::of(scenario);
    let text = if json {
        crate::provenance::json_with_provenance(&provenance, &completed.report)?
    } else {
        crate::output::orbit_ensemble::orbit_ensemble_text(&completed.report)
    };
    emit(&text)?;
    if let Some(out) = &completed.flags().out {
        crate::output::orbit_ensemble::write_orbit_ensemble(
            out,
            &completed.report,
            &completed.stars,
            &provenance,
        )?;
        if !json {
            emit(&format!("written: {}\n", out.display()))?;
        }
    }
    let path = completed.remove_checkpoint()?;
    notice(&format!(
        "orbits complete: checkpoint {} removed",
        path.display()
    ));
    Ok(())
}
