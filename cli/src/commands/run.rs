//! `erasure run [SCENARIO] [--seed N] [--stars N] [--threads N] [--out FILE.h5 [--per-star]] [--json]`:
//! load the scenario, run the encounter Monte Carlo, print the summary (table or JSON), and
//! optionally write the HDF5 file (with every star's final state under `/stars/` if
//! `--per-star`). `--threads` never changes a number in the results.
//!
//! `erasure run [SCENARIO] --star-range A..B --partial PART.h5`: one part of a job array: only
//! the stars [A, B) of the run (0 <= A < B <= `[ensemble] stars`; every star's
//! random stream is the one it has in the whole run), their statistics written to PART.h5
//! (`drive::part`, `output::partial`) and no table; `erasure merge` (`commands::merge`) joins
//! the parts.
//!
//! Order: the output path is vetted (`output::h5file::check_output`: not the scenario
//! file, not a special file, room for the estimated size) before the computation; the results
//! are printed before the HDF5 file is written, so a failed write loses the file and nothing
//! else. `--stars` goes through the scenario's validation like `[ensemble] stars`, and
//! `--threads` above the machine's cores is capped with a notice on stderr.
//!
//! `--checkpoint FILE.h5 --checkpoint-every-gyr X`: the run saves its whole state as it goes and
//! `erasure resume FILE.h5` continues it (`commands::resume`).
//! With a `[rare_events]` section the run also runs the conditioned ensembles (`report::rare`)
//! and appends their section to the table, the key `rare_events` to the JSON and the group
//! `/rare_events` to the HDF5 file; `--star-range` parts refuse such a scenario.
//!
//! The table or the JSON is `commands::common::render`, shared with `erasure merge` and
//! `erasure resume`, which print the same.

use super::common::{Counted, Terminal, capped_threads, clear, hybrid_warning, progress_bar, tick};
use crate::montecarlo::ensemble::StarRow;
use crate::output::stdout::emit;
use crate::scenario::Scenario;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Override the scenario's seed (shorthand for `--set seed=N`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override `[ensemble] stars` (shorthand for `--set ensemble.stars=N`).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub stars: Option<u64>,
    /// Worker threads (never changes a number in the results); at most the machine's cores.
    /// Under MPI (`--features mpi`), per rank; default there: this rank's cores divided by the
    /// ranks on its node (at least 1).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// Write the run to this HDF5 file (an existing file is refused before the run unless
    /// --force; a checkpoint, part or scenario file never).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write every star's final state to the HDF5 file's `/stars/` group (needs --out;
    /// memory grows with the number of stars, an estimate is printed first).
    #[arg(long)]
    pub per_star: bool,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long, conflicts_with = "partial")]
    pub json: bool,
    /// Run only the stars A..B (0 <= A < B <= [ensemble] stars; B excluded) as one part of a job
    /// array; needs --partial.
    #[arg(long, value_name = "A..B", value_parser = parse_star_range, requires = "partial")]
    pub star_range: Option<std::ops::Range<u64>>,
    /// Write the part of --star-range to this HDF5 file (for `erasure merge`); no table. An
    /// existing file is refused unless --force (a checkpoint or scenario file never).
    #[arg(long, value_name = "PART.h5", requires = "star_range", conflicts_with_all = ["out", "per_star"])]
    pub partial: Option<PathBuf>,
    /// Save the whole run state to this HDF5 file every --checkpoint-every-gyr of simulated
    /// time (atomically); `erasure resume FILE.h5` continues it (`commands::resume`). An
    /// existing checkpoint of the same run is continued; any other existing file is refused
    /// unless --force, and a checkpoint of another run, a part or a scenario file never.
    #[arg(long, value_name = "FILE.h5", requires = "checkpoint_every_gyr", conflicts_with_all = ["partial", "star_range"])]
    pub checkpoint: Option<PathBuf>,
    /// Simulated time between checkpoints, Gyr (rounded up to the next output time).
    #[arg(long, value_name = "GYR", requires = "checkpoint")]
    pub checkpoint_every_gyr: Option<f64>,
    #[command(flatten)]
    pub force: super::ForceArg,
}

/// `A..B` (two unsigned integers) as the range [A, B).
fn parse_star_range(text: &str) -> Result<std::ops::Range<u64>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("{text:?}: expected A..B, e.g. 0..5000 (stars A to B-1)"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<u64>()
            .map_err(|_| format!("{text:?}: {s:?} is not a star index (an unsigned integer)"))
    };
    Ok(number(a)?..number(b)?)
}

// The run's setup and ensemble are the library's (`report::run`), shared with validation/ and
// tests/.
use crate::report::run::{RunOutput, setup};

pub fn execute(#[allow(unused_mut)] mut args: Args) -> anyhow::Result<()> {
    // Under MPI: which rank this is, ranks > 0 silenced, --threads per rank (`commands::mpi`).
    #[cfg(feature = "mpi")]
    let mut ranks = {
        let mut request = args.request();
        let ranks = super::mpi::Ranks::start(&mut request)?;
        args.threads = request.threads;
        ranks
    };
    args.force.apply();
    // `--seed` and `--stars` are shorthands for `--set`, applied after it.
    let integer = |flag: &str, n: u64| {
        i64::try_from(n).map(toml::Value::Integer).map_err(|_| {
            anyhow::anyhow!("{flag} {n}: allowed: at most {} (a TOML integer)", i64::MAX)
        })
    };
    let mut shorthands = Vec::new();
    if let Some(seed) = args.seed {
        shorthands.push(super::Shorthand {
            flag: "--seed",
            key: "seed",
            value: integer("--seed", seed)?,
        });
    }
    if let Some(stars) = args.stars {
        shorthands.push(super::Shorthand {
            flag: "--stars",
            key: "ensemble.stars",
            value: integer("--stars", stars)?,
        });
    }
    let scenario = args.scenario.load(&shorthands)?;
    let threads = capped_threads(args.threads);
    let setup = setup(&scenario)?;
    if let (Some(range), Some(partial)) = (&args.star_range, &args.partial) {
        return run_part(&scenario, &setup, range.clone(), partial, threads);
    }
    anyhow::ensure!(
        !args.per_star || args.out.is_some(),
        "--per-star writes the stars to the HDF5 file: give --out FILE.h5 too"
    );
    if let Some(out) = &args.out {
        let times = setup.spec.output_times().len() as u64;
        let estimate = crate::output::h5file::estimated_size(
            12 * setup.spec.stars + 12 * times,
            24,
            scenario.resolved_toml().len() as u64,
        );
        crate::output::h5file::check_output(out, estimate)?;
    }
    if args.per_star {
        let bytes = setup.spec.stars as f64 * StarRow::BYTES as f64;
        crate::output::stdout::notice(&format!(
            "--per-star: keeping {} stars x {} bytes = {:.1} MiB in memory until the file is written",
            setup.spec.stars,
            StarRow::BYTES,
            bytes / (1024.0 * 1024.0)
        ));
    }

    if let (Some(path), Some(every_gyr)) = (&args.checkpoint, args.checkpoint_every_gyr) {
        anyhow::ensure!(
            scenario.rare_events.is_none(),
            "--checkpoint: a checkpointed run saves the ordinary ensemble only; the scenario's [rare_events] section needs an uncheckpointed `erasure run` (remove the section or --checkpoint)"
        );
        let out = args.out.as_deref().map(std::path::absolute).transpose()?;
        let flags = crate::output::checkpoint::RunFlags {
            out,
            per_star: args.per_star,
            json: args.json,
            every_gyr,
        };
        let pending = crate::drive::checkpointed::start(&scenario, path, flags)?;
        return super::common::drive_checkpointed(&scenario, &setup, pending, threads, args.json);
    }

    let bar = progress_bar(setup.spec.stars, Counted::Stars);
    let progress = || tick(&bar);
    #[cfg(not(feature = "mpi"))]
    let RunOutput { stars, summary, .. } =
        crate::report::run::run_scenario(&setup, Some(threads), args.per_star, &progress)?;
    // Under MPI each rank runs its share of the stars and rank 0 goes on with the merged run.
    #[cfg(feature = "mpi")]
    let Some(RunOutput { stars, summary, .. }) =
        ranks.run_scenario(&scenario, &setup, threads, args.per_star, &progress)?
    else {
        return Ok(());
    };
    clear(&bar);
    hybrid_warning(&summary);
    // `[rare_events]`: the conditioned ensembles, one per count k (`report::rare`).
    let rare = match &scenario.rare_events {
        None => None,
        Some(config) => {
            let bar = progress_bar(
                setup.spec.stars * config.counts.len() as u64,
                Counted::Stars,
            );
            let progress = || tick(&bar);
            let report = crate::report::rare::rare_events(
                &setup,
                config,
                &summary,
                Some(threads),
                &progress,
            )?;
            clear(&bar);
            Some(report)
        }
    };

    // Results first, whatever the file's fate.
    emit(&printed(
        &summary,
        rare.as_ref(),
        &scenario,
        threads,
        args.json,
    )?)?;
    if let Some(out) = &args.out {
        crate::output::hdf5::write_run_with_rare_events(
            out,
            &summary,
            stars.as_deref(),
            &scenario.resolved_toml(),
            rare.as_ref(),
        )?;
        if !args.json {
            emit(&format!("written: {}\n", out.display()))?;
        }
    }
    Ok(())
}

/// One part of a job array: the stars `range` of the run, written to `partial` (module docs;
/// the part itself is the library's `drive::part`).
fn run_part(
    scenario: &Scenario,
    setup: &crate::montecarlo::summary::RunSetup,
    range: std::ops::Range<u64>,
    partial: &std::path::Path,
    threads: usize,
) -> anyhow::Result<()> {
    let terminal = Terminal::default();
    crate::drive::part::run_part(scenario, setup, range.clone(), partial, threads, &terminal)?;
    clear(&terminal.into_bar());
    emit(&format!(
        "part written: stars {}..{} of {} (star {} to {}) to {}\n",
        range.start,
        range.end,
        setup.spec.stars,
        range.start,
        range.end - 1,
        partial.display()
    ))?;
    Ok(())
}

/// What `erasure run` prints: the summary (`common::render`), and with `[rare_events]` their
/// section of the table or their key `rare_events` in the one JSON object.
fn printed(
    summary: &crate::montecarlo::summary::RunSummary,
    rare: Option<&crate::report::rare::RareEventsReport>,
    scenario: &Scenario,
    threads: usize,
    json: bool,
) -> anyhow::Result<String> {
    match (rare, json) {
        (None, _) => super::common::render(summary, scenario, threads, json),
        (Some(r), true) => {
            let mut value = super::common::run_value(summary, scenario, threads)?;
            value["rare_events"] = serde_json::to_value(r)?;
            super::common::json_text(&value)
        }
        (Some(r), false) => {
            let mut text = super::common::render(summary, scenario, threads, false)?;
            text.push('\n');
            text.push_str(&crate::output::rare_events::table(r));
            Ok(text)
        }
    }
}

impl Args {
    /// What `commands::mpi` needs of these arguments.
    #[cfg(feature = "mpi")]
    fn request(&self) -> super::common::RunRequest {
        super::common::RunRequest {
            threads: self.threads,
            part: self.partial.is_some(),
            checkpoint: self.checkpoint.is_some(),
        }
    }
}
