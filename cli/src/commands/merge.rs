//! `erasure merge PART.h5... --out RUN.h5 [--json]`: join the parts of a job array,
//! written by `erasure run --star-range A..B --partial PART.h5`, into the run they
//! share: print its table (or JSON) as `erasure run` does and write RUN.h5 as `erasure run
//! --out` does.
//!
//! Refused, with a message naming the file: a file that is not a whole part
//! (`output::partial::read_part`: truncated, corrupted, another kind of file); parts written by
//! another version or git commit of erasure than this one (the summary computed here must be the
//! one the parts' program would compute); parts of different resolved scenarios (which holds the
//! seed) or seeds; ranges that overlap, leave stars out, or do not end at `[ensemble] stars`
//! (the union must be exactly 0..N); an accumulator whose output times, mass bins, free series,
//! shapes or counts are not those of the scenario (`EnsembleAccumulator::validate`); an `--out`
//! that is one of the parts.
//!
//! Bit-identity: the parts are merged in star order whatever the order of the arguments
//! (`montecarlo::accumulate`: the exact sums make any partition of 0..N give the accumulator
//! of one run), and the predictions and the sampler's diagnostics are computed once here as in
//! one run, so the summary, the JSON and RUN.h5 are those of `erasure run` with the same
//! scenario, provenance's command line aside. The `threads` shown is the largest any part used
//! (it changes no number).

use crate::output::partial::{Part, read_part};
use crate::output::stdout::emit;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The part files (any order), from `erasure run --star-range A..B --partial PART.h5`.
    #[arg(required = true, value_name = "PART.h5")]
    pub parts: Vec<PathBuf>,
    /// Write the merged run to this HDF5 file (the layout of `erasure run --out`). An existing
    /// file is refused before the merge unless --force; a part, a checkpoint or a scenario
    /// file never.
    #[arg(long, value_name = "RUN.h5")]
    pub out: PathBuf,
    #[command(flatten)]
    pub force: super::ForceArg,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    args.force.apply();
    if let Ok(out) = std::fs::metadata(&args.out)
        && let Some(part) = args.parts.iter().find(|p| {
            std::fs::metadata(p).is_ok_and(|m| m.dev() == out.dev() && m.ino() == out.ino())
        })
    {
        anyhow::bail!(
            "--out {}: refusing to write the output here: it is the part {}; choose another name",
            args.out.display(),
            part.display()
        );
    }
    let mut parts: Vec<(&Path, Part)> = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        parts.push((path, read_part(path)?));
    }
    let (first_path, first) = &parts[0];
    for (path, part) in &parts {
        for (what, this, program) in [
            ("version", &part.version, crate::provenance::VERSION),
            (
                "git commit",
                &part.git_commit,
                crate::provenance::git_commit(),
            ),
        ] {
            anyhow::ensure!(
                this == program,
                "{}: written by erasure {what} {this}; this erasure is {what} {program} (merge \
                 with the program that wrote the parts)",
                path.display()
            );
        }
        let differs = |what: &str| {
            anyhow::anyhow!(
                "{}: its {what} differs from that of {}: the parts are not of one run",
                path.display(),
                first_path.display()
            )
        };
        if part.seed != first.seed {
            return Err(differs(&format!(
                "seed ({} against {})",
                part.seed, first.seed
            )));
        }
        if part.scenario_toml != first.scenario_toml {
            return Err(differs("resolved scenario (root attribute `scenario`)"));
        }
        if part.stars_total != first.stars_total {
            return Err(differs("number of stars"));
        }
    }
    let first_path = first_path.to_path_buf();
    let stars = first.stars_total;
    let source = first.scenario_source.clone();
    let scenario_toml = first.scenario_toml.clone();
    let threads = parts.iter().map(|(_, p)| p.threads).max().unwrap_or(1) as usize;

    // Star order, then the union must be exactly 0..N.
    parts.sort_by_key(|(_, p)| (p.range().start, p.range().end));
    let mut covered = 0..0;
    let mut last_path: Option<&Path> = None;
    for (path, part) in &parts {
        let range = part.range();
        if range.start > covered.end {
            anyhow::bail!(
                "stars {}..{} are in no part (the parts up to {} end at star {}, {} starts at star {})",
                covered.end,
                range.start,
                last_path.map_or("the start".into(), |p| p.display().to_string()),
                covered.end,
                path.display(),
                range.start
            );
        }
        if range.start < covered.end {
            anyhow::bail!(
                "{}: its stars {}..{} overlap those of {} (up to star {})",
                path.display(),
                range.start,
                range.end,
                last_path.map_or("?".into(), |p| p.display().to_string()),
                covered.end
            );
        }
        covered.end = range.end;
        last_path = Some(path);
    }
    anyhow::ensure!(
        covered.end == stars,
        "stars {}..{stars} are in no part (the last, {}, ends at star {}; the run has {stars})",
        covered.end,
        last_path.map_or("?".into(), |p| p.display().to_string()),
        covered.end
    );

    let scenario = crate::scenario::parse(&scenario_toml, &source)?;
    anyhow::ensure!(
        scenario.ensemble.stars == stars,
        "{}: its scenario has [ensemble] stars = {}, its `stars_total` is {stars}",
        first_path.display(),
        scenario.ensemble.stars
    );
    let setup = crate::report::run::setup(&scenario)?;
    let times = setup.spec.output_times().len() as u64;
    crate::output::h5file::check_output(
        &args.out,
        crate::output::h5file::estimated_size(12 * times, 24, scenario_toml.len() as u64),
    )?;

    // every part against the scenario's output times, mass bins and free series
    let predictions = crate::montecarlo::summary::Predictions::new(&setup);
    let sampler = setup.sampler();
    let output_times = setup.spec.output_times();
    let edges = crate::montecarlo::EncounterSampler::mass_bin_edges(&sampler);
    for (path, part) in &parts {
        part.accumulator
            .validate(&output_times, edges, Some(predictions.free_series()))
            .map_err(|e| {
                anyhow::anyhow!(
                    "{}: not a usable erasure part of its scenario: {e}",
                    path.display()
                )
            })?;
    }
    let mut accumulator = parts[0].1.accumulator.clone();
    for (path, part) in &parts[1..] {
        accumulator
            .merge(&part.accumulator)
            .map_err(|e| anyhow::anyhow!("{}: cannot merge it: {e}", path.display()))?;
    }
    let mut summary = crate::montecarlo::summary::summarise(&setup, &predictions, &accumulator);
    summary.hybrid = sampler.diagnostics().cloned();
    super::common::hybrid_warning(&summary);
    emit(&super::common::render(
        &summary, &scenario, threads, args.json,
    )?)?;
    crate::output::hdf5::write_run(&args.out, &summary, None, &scenario_toml)?;
    if !args.json {
        emit(&format!(
            "written: {} (merged from {} parts)\n",
            args.out.display(),
            parts.len()
        ))?;
    }
    Ok(())
}
