//! `erasure run [SCENARIO] [--seed N] [--stars N] [--threads N] [--out FILE.h5 [--per-star]] [--json]`:
//! load the scenario, run the encounter Monte Carlo, print the summary (table or JSON), and
//! optionally write the HDF5 file (with every star's final state under `/stars/` if
//! `--per-star`). `--threads` never changes a number in the results.
//!
//! `erasure run [SCENARIO] --star-range A..B --partial PART.h5`: one part of a job array: only
//! the stars [A, B) of the run (0 <= A < B <= `[ensemble] stars`; every star's
//! random stream is the one it has in the whole run), their statistics written to PART.h5
//! (`output::partial`) and no table; `erasure merge` (`commands::merge`) joins the parts.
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
//! [`render`] (the table or the JSON) is shared with `erasure merge`, which prints the same.

use crate::montecarlo::ensemble::StarRow;
use crate::montecarlo::summary::RunSummary;
use crate::output::run_json::run_json;
use crate::output::stdout::emit;
use crate::scenario::Scenario;
use std::io::IsTerminal;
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
    let mut ranks = super::mpi::Ranks::start_run(&mut args)?;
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
        return super::resume::start(&scenario, &setup, path, flags, threads);
    }

    let bar = progress_bar(setup.spec.stars);
    let progress = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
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
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    hybrid_warning(&summary);
    // `[rare_events]`: the conditioned ensembles, one per count k (`report::rare`).
    let rare = match &scenario.rare_events {
        None => None,
        Some(config) => {
            let bar = progress_bar(setup.spec.stars * config.counts.len() as u64);
            let progress = || {
                if let Some(b) = &bar {
                    b.inc(1);
                }
            };
            let report = crate::report::rare::rare_events(
                &setup,
                config,
                &summary,
                Some(threads),
                &progress,
            )?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            Some(report)
        }
    };

    // Results first, whatever the file's fate.
    let mut text = render(&summary, &scenario, threads, args.json)?;
    if let Some(r) = &rare {
        if args.json {
            let mut value: serde_json::Value = serde_json::from_str(&text)?;
            value["rare_events"] = serde_json::to_value(r)?;
            text = format!("{}\n", serde_json::to_string_pretty(&value)?);
        } else {
            text.push('\n');
            text.push_str(&crate::output::rare_events::table(r));
        }
    }
    emit(&text)?;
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

/// A progress bar of `stars` stars on stderr when it is a terminal.
pub(crate) fn progress_bar(stars: u64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(stars),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} stars {pos}/{len} [{elapsed_precise} < {eta_precise}] {wide_bar}",
        )
        .expect("a valid template"),
    );
    Some(bar)
}

/// The hybrid sampler's warning on stderr when its fourth-cumulant bound fails.
pub(crate) fn hybrid_warning(summary: &RunSummary) {
    if let Some(h) = summary.hybrid.as_ref().filter(|h| !h.kurtosis_ok) {
        crate::output::stdout::notice(&format!(
            "warning: hybrid sampler: the fourth cumulant of the weak sums changes the escape rate by {:.1e} (> {:.0e}); lower [ensemble] weak_kick_limit ({})",
            h.escape_rate_correction, h.escape_rate_correction_bound, h.weak_kick_limit
        ));
    }
}

/// One part of a job array: the stars `range` of the run, written to `partial` (module docs).
fn run_part(
    scenario: &Scenario,
    setup: &crate::montecarlo::summary::RunSetup,
    range: std::ops::Range<u64>,
    partial: &std::path::Path,
    threads: usize,
) -> anyhow::Result<()> {
    let stars = setup.spec.stars;
    anyhow::ensure!(
        scenario.rare_events.is_none(),
        "--star-range: a job-array part runs the ordinary ensemble only; the scenario's [rare_events] section needs a whole `erasure run` (remove the section for the parts)"
    );
    anyhow::ensure!(
        range.start < range.end && range.end <= stars,
        "--star-range {}..{}: allowed: 0 <= A < B <= [ensemble] stars = {stars} (stars A to B-1)",
        range.start,
        range.end
    );
    // The accumulator's JSON: per output time, (mass decades + 1) x 4 power sums of at most 67
    // limbs of at most 20 digits, and a few hundred bytes of plain numbers.
    let mass_function = &setup.population.mass_function;
    let decades = (mass_function.mass_max / mass_function.mass_min)
        .log10()
        .ceil()
        .max(1.0) as u64;
    let times = setup.spec.output_times().len() as u64;
    let json_bytes = times * (decades + 2) * 4 * 67 * 21 + 4096;
    let estimate = crate::output::h5file::estimated_size(
        0,
        1,
        json_bytes + scenario.resolved_toml().len() as u64,
    );
    crate::output::h5file::check_output_of(
        partial,
        estimate,
        crate::output::h5file::OutputKind::Part,
    )?;
    let bar = progress_bar(range.end - range.start);
    let progress = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let accumulator =
        crate::report::run::run_range(setup, range.clone(), Some(threads), &progress)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    crate::output::partial::write_part(
        partial,
        &crate::provenance::Provenance::of(scenario),
        &scenario.source,
        stars,
        threads as u64,
        &accumulator,
    )?;
    emit(&format!(
        "part written: stars {}..{} of {stars} (star {} to {}) to {}\n",
        range.start,
        range.end,
        range.start,
        range.end - 1,
        partial.display()
    ))?;
    Ok(())
}

/// The run's summary as `erasure run` prints it: the table, or with `json` one JSON object
/// (`output::run_json` with the scenario's resonance provenance and the output's provenance).
/// `threads` is shown as given (it changes no other number).
pub fn render(
    summary: &RunSummary,
    scenario: &Scenario,
    threads: usize,
    json: bool,
) -> anyhow::Result<String> {
    Ok(if json {
        let mut value = run_json(summary, threads, scenario.resolved_json());
        value["resonance_provenance"] = scenario.resonance_provenance().into();
        value["provenance"] = serde_json::to_value(crate::provenance::Provenance::of(scenario))?;
        format!("{}\n", serde_json::to_string_pretty(&value)?)
    } else {
        table(summary, scenario, threads)
    })
}

/// `--threads` (default: rayon's, the machine's cores), capped at the cores this process may
/// use (`std::thread::available_parallelism`) with a notice: more threads than cores only
/// slow the run (10000 threads turned a 3 s run into 133 s).
pub(crate) fn capped_threads(requested: Option<u64>) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    match requested {
        // rayon's default (RAYON_NUM_THREADS, else the cores), found without starting rayon's
        // global pool: that would spawn its threads here, and a refused thread there is a
        // panic, where the run's own pool reports it as an error saying what to try
        None => std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&n| n > 0)
            .unwrap_or(cores)
            .clamp(1, cores),
        Some(n) if n > cores as u64 => {
            crate::output::stdout::notice(&format!(
                "--threads {n} is more than the {cores} cores available to this process; using {cores}"
            ));
            cores
        }
        Some(n) => n as usize,
    }
}

/// The text table (`output::run_table`).
fn table(s: &RunSummary, scenario: &Scenario, threads: usize) -> String {
    crate::output::run_table::run_text(s, scenario, threads)
}
