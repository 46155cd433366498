//! `erasure scan [SCENARIO] [--set K=V ...] --vary KEY=V1,V2,... [--vary ...] --out FILE.h5
//! [--json] [--threads N] [--yes]`: a parameter scan, the product of the
//! `--vary` values, one Monte Carlo run per point (`report::scan`).
//!
//! Order: parse the axes; plan the scan, which validates every point's scenario and builds
//! every point's setup before anything runs (a bad value anywhere is reported first, naming
//! the point, the key and the value); print the number of points and the expected work on
//! stderr; refuse a scan above [`MAX_POINTS_UNCONFIRMED`] points or
//! [`MAX_WORK_UNCONFIRMED`] work without `--yes`; vet the output path
//! (`output::h5file::check_output` as for `erasure run --out`: an existing file is refused
//! unless `--force`, `output::overwrite`); run the points one after another, each on all threads (the bits do not depend
//! on the thread count), with a progress bar on stderr when it is a terminal and a notice per
//! finished point; print the table or the JSON; write the file. A point that fails stops the
//! scan before any file is written.
//!
//! Under MPI (`--features mpi`, `mpirun -n K erasure scan ...`): every rank does the same up to
//! the points, which the ranks deal among themselves round-robin (the point of index i on rank
//! i mod K), each point whole on its rank's `--threads`; rank 0 gathers them in point order and
//! goes on alone (prints, writes), with the bits of the one-process scan (`commands::mpi`,
//! "Scans", says why round-robin and what crosses ranks). A point that fails on any rank ends
//! the scan with its error, said by rank 0, and no file.

use super::common::{Counted, capped_threads, clear, hybrid_warning, progress_bar, tick};
use crate::output::stdout::{emit, notice};
use crate::provenance::{Provenance, json_with_provenance};
use crate::report::scan::{
    MAX_POINTS_UNCONFIRMED, MAX_WORK_UNCONFIRMED, PointResult, ScanAxis, ScanDefinition, ScanError,
    ScanPlan, overrides_text,
};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Vary one scenario key over a list of values (repeatable; the scan is the product of all
    /// the lists). KEY is `seed` or `section.key` as for --set; the values are separated by
    /// commas, each a TOML value or a bare word taken as a string, e.g.
    /// `--vary subhaloes.wdm_mass_kev=3,6,12` or `--vary bar.normalisation=corotation,as_printed`.
    /// Commas inside [...], {...}, "..." or '...' do not separate values, so arrays and quoted
    /// strings may contain them: `--vary 'flyby.delays_gyr=[0.0, 0.1],[0.2]'`. Put the whole
    /// argument in single quotes when a value has double quotes, brackets or spaces, so that the
    /// shell passes them on.
    #[arg(long = "vary", value_name = "KEY=V1,V2,...", value_parser = super::Unechoed(parse_vary), required = true)]
    pub vary: Vec<ScanAxis>,
    /// The HDF5 file of the scan (a group per point and the summary table). An existing file
    /// is refused before the scan unless --force (a checkpoint, part or scenario file never).
    #[arg(long, value_name = "FILE.h5")]
    pub out: PathBuf,
    #[command(flatten)]
    pub force: super::ForceArg,
    /// Print the summary as one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads of every point's run (never changes a number in the results); at most
    /// the machine's cores. Under MPI (`--features mpi`), per rank; default there: this rank's
    /// cores divided by the ranks on its node (at least 1).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// Run a scan of more than 100 points, or of more expected work than one `erasure run` may
    /// have (1e13 encounters plus pendulum steps, about 16 days of one core).
    #[arg(long)]
    pub yes: bool,
}

/// `KEY=V1,V2,...` as an axis: split at the first `=`, then at the commas outside brackets,
/// braces and quotes (see `--vary`'s help), each value parsed as `--set` parses one
/// (`scenario::parse_assignment`: TOML, or else a bare string).
pub fn parse_vary(text: &str) -> Result<ScanAxis, String> {
    let shown = crate::scenario::error::shortened(text);
    let (key, values) = text.split_once('=').ok_or_else(|| {
        format!("`{shown}`: expected KEY=V1,V2,..., e.g. subhaloes.wdm_mass_kev=3,6,12")
    })?;
    let key = key.trim();
    if key.is_empty() {
        return Err(format!("`{shown}`: the key before `=` is empty"));
    }
    let pieces = split_top_level(values).map_err(|why| format!("`{shown}`: {why}"))?;
    let mut parsed = Vec::with_capacity(pieces.len());
    for (k, piece) in pieces.iter().enumerate() {
        if piece.trim().is_empty() {
            let key = crate::scenario::error::shortened(key);
            return Err(format!(
                "`{shown}`: value {} of {key} is empty (expected {key}=V1,V2,... with no empty value)",
                k + 1
            ));
        }
        let (_, value) = crate::scenario::parse_assignment(&format!("{key}={piece}"))?;
        parsed.push(value);
    }
    Ok(ScanAxis {
        key: key.to_string(),
        values: parsed,
    })
}

/// `text` split at the commas that are not inside `[...]`, `{...}`, `"..."` (where `\`
/// escapes the next character, as in TOML basic strings) or `'...'` (TOML literal strings).
fn split_top_level(text: &str) -> Result<Vec<String>, String> {
    let mut pieces = Vec::new();
    let mut current = String::new();
    let mut depth: Vec<char> = Vec::new();
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for c in text.chars() {
        if let Some(q) = quote {
            current.push(c);
            if escaped {
                escaped = false;
            } else if q == '"' && c == '\\' {
                escaped = true;
            } else if c == q {
                quote = None;
            }
            continue;
        }
        match c {
            '"' | '\'' => quote = Some(c),
            '[' => depth.push(']'),
            '{' => depth.push('}'),
            ']' | '}' => match depth.pop() {
                Some(close) if close == c => {}
                _ => return Err(format!("an unmatched `{c}`")),
            },
            ',' if depth.is_empty() => {
                pieces.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    if let Some(q) = quote {
        return Err(format!("a {q} quote is not closed"));
    }
    if let Some(close) = depth.last() {
        return Err(format!("a bracket is not closed (missing `{close}`)"));
    }
    pieces.push(current);
    Ok(pieces)
}

/// Run the points `indices` of `plan` one after another, each on `threads` threads (the bits do
/// not depend on the thread count), with a progress bar per point on a terminal, its hybrid
/// sampler warning and a notice when it ends; the results in the order of `indices`. The
/// one-process scan runs all the points so; under MPI rank 0 runs its own share so.
fn run_points(
    plan: &ScanPlan,
    indices: &[usize],
    threads: usize,
) -> Result<Vec<PointResult>, ScanError> {
    let started = Instant::now();
    let mut results = Vec::with_capacity(indices.len());
    for (k, &i) in indices.iter().enumerate() {
        let point = &plan.points[i];
        let point_started = Instant::now();
        let counted = Counted::ScanPoint {
            point: i,
            count: plan.len(),
        };
        let bar = progress_bar(point.setup.spec.stars, counted);
        let progress = || tick(&bar);
        let result = plan.run_point(i, Some(threads), &progress)?;
        clear(&bar);
        hybrid_warning(&result.summary);
        // The mean time per point so far: the expected work is a poor clock for the hybrid
        // sampler, whose cost is mostly pendulum steps and the few strong encounters.
        let elapsed = started.elapsed().as_secs_f64();
        let left = if k + 1 < indices.len() {
            format!(
                "; about {:.0} s left at the mean time per point so far",
                elapsed / (k + 1) as f64 * (indices.len() - k - 1) as f64
            )
        } else {
            String::new()
        };
        notice(&format!(
            "scan point {} of {} done in {:.1} s ({}){left}",
            i + 1,
            plan.len(),
            point_started.elapsed().as_secs_f64(),
            overrides_text(&point.overrides)
        ));
        results.push(result);
    }
    Ok(results)
}

pub fn execute(#[allow(unused_mut)] mut args: Args) -> anyhow::Result<()> {
    // Under MPI: which rank this is, ranks > 0 silenced, --threads per rank (`commands::mpi`).
    #[cfg(feature = "mpi")]
    let mut ranks = {
        // a scan has no one-process flag (no job-array part, no checkpoint)
        let mut request = super::common::RunRequest {
            threads: args.threads,
            part: false,
            checkpoint: false,
        };
        let ranks = super::mpi::Ranks::start(&mut request)?;
        args.threads = request.threads;
        ranks
    };
    args.force.apply();
    let base = args.scenario.load(&[])?;
    if let Some(axis) = args
        .vary
        .iter()
        .find(|a| args.scenario.set.iter().any(|(k, _)| *k == a.key))
    {
        return Err(crate::report::scan::ScanError::AlsoSet {
            key: axis.key.clone(),
        }
        .into());
    }
    let definition = ScanDefinition::new(args.vary.clone())?;
    let lengths: Vec<String> = definition
        .axes
        .iter()
        .map(|a| a.values.len().to_string())
        .collect();
    if let Some(n) = definition.point_count()
        && n > MAX_POINTS_UNCONFIRMED
        && !args.yes
    {
        anyhow::bail!(
            "the scan has {n} points ({} values); more than {MAX_POINTS_UNCONFIRMED} points need --yes (is the product what you meant?)",
            lengths.join(" x ")
        );
    }
    let plan = crate::report::scan::plan(&base, definition)?;
    let work = plan.total_work();
    notice(&format!(
        "scan: {} points ({} values), expected work {work:.3e} encounters plus pendulum steps (all encounters; the hybrid sampler draws fewer one by one)",
        plan.len(),
        lengths.join(" x ")
    ));
    anyhow::ensure!(
        work <= MAX_WORK_UNCONFIRMED || args.yes,
        "the scan's expected work {work:.3e} is above {MAX_WORK_UNCONFIRMED:e} (one `erasure run`'s limit, about 16 days of one core); give --yes to run it anyway"
    );

    // The output: the checks of every output, with the one overwrite policy
    // (`output::overwrite`: an existing file only with --force).
    let (values, datasets, text_bytes) = plan.points.iter().fold((0, 20, 0), |(v, d, t), p| {
        let times = p.setup.spec.output_times().len() as u64;
        (
            v + 12 * times + 16 * 12 + 16,
            d + 24,
            t + p.scenario.resolved_toml().len() as u64 + 256,
        )
    });
    crate::output::h5file::check_output(
        &args.out,
        crate::output::h5file::estimated_size(values, datasets, text_bytes),
    )?;

    let threads = capped_threads(args.threads);
    #[cfg(not(feature = "mpi"))]
    let results = run_points(&plan, &(0..plan.len()).collect::<Vec<_>>(), threads)?;
    // Under MPI the ranks deal the points among themselves and rank 0 goes on with all of them
    // in point order (`commands::mpi`); the other ranks stop here.
    #[cfg(feature = "mpi")]
    let Some(results) = ranks.run_scan(
        &plan,
        threads,
        |mine| run_points(&plan, mine, threads),
        |mine| {
            mine.iter()
                .map(|&i| plan.run_point_share(i, Some(threads), &|| ()))
                .collect()
        },
    )?
    else {
        return Ok(());
    };
    let (report, summaries) = crate::report::scan::assemble(&plan, results);
    let provenance = Provenance::of(&base);

    // Results first, whatever the file's fate.
    emit(&if args.json {
        json_with_provenance(&provenance, &report)?
    } else {
        crate::output::scan_table::scan_text(&report)
    })?;
    let tomls: Vec<String> = plan
        .points
        .iter()
        .map(|p| p.scenario.resolved_toml())
        .collect();
    let runs: Vec<crate::output::scan_hdf5::PointRun> = tomls
        .iter()
        .zip(&summaries)
        .map(
            |(scenario_toml, summary)| crate::output::scan_hdf5::PointRun {
                scenario_toml,
                summary,
            },
        )
        .collect();
    crate::output::scan_hdf5::write_scan(&args.out, &provenance, &report, &runs)?;
    if !args.json {
        emit(&format!("written: {}\n", args.out.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_at_top_level_commas_only() {
        let a = parse_vary("subhaloes.wdm_mass_kev=3,6, 12").unwrap();
        assert_eq!(a.key, "subhaloes.wdm_mass_kev");
        assert_eq!(
            a.values,
            [3, 6, 12].map(toml::Value::Integer).to_vec(),
            "integers"
        );
        let a = parse_vary(r#"bar.normalisation="corotation","as_printed""#).unwrap();
        assert_eq!(
            a.values,
            ["corotation", "as_printed"].map(|s| toml::Value::String(s.into()))
        );
        let a = parse_vary("bar.normalisation=corotation,as_printed").unwrap();
        assert_eq!(a.values.len(), 2);
        let a = parse_vary(r#"k=[0.0, 0.1],[0.2],"a,b",'c,d',"e\",f""#).unwrap();
        assert_eq!(a.values.len(), 5, "{:?}", a.values);
        assert_eq!(a.values[0].as_array().map(Vec::len), Some(2));
        assert_eq!(a.values[2], toml::Value::String("a,b".into()));
        assert_eq!(a.values[3], toml::Value::String("c,d".into()));
        assert_eq!(a.values[4], toml::Value::String("e\",f".into()));
    }

    #[test]
    fn empty_values_and_unbalanced_text_are_refused() {
        for bad in [
            "k=", "k=1,,2", "k=1,", "=1,2", "k", "k=[1,2", "k=\"a,b", "k=1]",
        ] {
            assert!(parse_vary(bad).is_err(), "{bad} should be refused");
        }
    }
}
