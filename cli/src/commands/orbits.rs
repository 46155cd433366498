//! `erasure orbits [SCENARIO] [--seed N] [--stars N] [--threads N] [--out FILE.h5] [--json]`:
//! the orbit ensemble (`report::orbit_ensemble`, `montecarlo::orbits`): `[orbits] stars`
//! resonant stars integrated through their own sampled subhalo encounters, escapes read from
//! their slow angles and D from the subhaloes' torque, printed as a table (or JSON with
//! provenance) and optionally written to HDF5.
//!
//! As `erasure run`: `--seed` and `--stars` are shorthands for `--set seed=N` and
//! `--set orbits.stars=N`; `--threads` never changes a number; the output path is vetted (and
//! an existing file refused unless --force) before any orbit, and the memory the run will hold
//! is estimated and refused above what is available; results are printed before the file is
//! written.
//!
//! `--checkpoint FILE.h5 [--checkpoint-every-stars N]` (default 100) saves the finished stars
//! after every N (`drive::orbits`, `output::orbit_checkpoint`); `erasure resume FILE.h5`
//! continues, a signal (SIGINT, SIGTERM, SIGHUP) stops the run once the stars in flight finish
//! and saves, and `orbits --checkpoint FILE` on an existing checkpoint of the same run
//! continues it. The outputs are the uninterrupted run's bit for bit (provenance's command
//! line aside; `cli/tests/cli/orbit_checkpoints.rs`).

use super::common::{Counted, capped_threads, clear, progress_bar, tick};
use crate::output::stdout::{emit, notice};
use crate::provenance::{Provenance, json_with_provenance};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Override the scenario's seed (shorthand for `--set seed=N`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override `[orbits] stars` (shorthand for `--set orbits.stars=N`).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub stars: Option<u64>,
    /// Worker threads (never changes a number in the results); at most the machine's cores.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// Write the ensemble to this HDF5 file (an existing file is refused before the run unless
    /// --force).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Save the finished stars to this HDF5 file after every --checkpoint-every-stars stars
    /// (atomically); `erasure resume FILE.h5` continues it, and the results are the
    /// uninterrupted run's bit for bit. An existing checkpoint of the same run is continued;
    /// any other existing file is refused unless --force, and a checkpoint of another run, a
    /// part or a scenario file never.
    #[arg(long, value_name = "FILE.h5")]
    pub checkpoint: Option<PathBuf>,
    /// Finished stars between checkpoints.
    #[arg(long, value_name = "N", requires = "checkpoint", default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    pub checkpoint_every_stars: u64,
    #[command(flatten)]
    pub force: super::ForceArg,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    args.force.apply();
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
            key: "orbits.stars",
            value: integer("--stars", stars)?,
        });
    }
    let scenario = args.scenario.load(&shorthands)?;
    let threads = capped_threads(args.threads);
    let spec = crate::report::orbit_ensemble::spec(&scenario)?;
    let needed = crate::report::orbit_ensemble::memory_estimate(&spec, threads);
    if let Some(m) = crate::scenario::limits::available_memory()
        && needed >= m.bytes
    {
        anyhow::bail!(
            "orbits: the ensemble would hold about {} in memory, more than the {} available (the \
             limit that binds: {}); use fewer stars (--stars) or threads (--threads)",
            crate::output::h5file::human_bytes(needed),
            crate::output::h5file::human_bytes(m.bytes),
            m.source
        );
    }
    if let Some(out) = &args.out {
        let estimate = crate::output::orbit_ensemble::estimated_file_size(
            spec.stars,
            spec.output_times().len() as u64,
            scenario.resolved_toml().len() as u64,
        );
        crate::output::h5file::check_output(out, estimate)?;
    }
    if !args.json {
        notice(&format!(
            "orbits: {} stars, about {:.0} encounters each, {} in memory",
            spec.stars,
            spec.expected_encounters(),
            crate::output::h5file::human_bytes(needed)
        ));
    }
    if let Some(path) = &args.checkpoint {
        let out = args.out.as_deref().map(std::path::absolute).transpose()?;
        let flags = crate::output::orbit_checkpoint::OrbitFlags {
            out,
            json: args.json,
            every_stars: args.checkpoint_every_stars,
        };
        let pending = crate::drive::orbits::start(&scenario, path, flags)?;
        return super::common::drive_orbits(&scenario, pending, threads, args.json);
    }
    let bar = progress_bar(spec.stars, Counted::Stars);
    let progress = || tick(&bar);
    let (stars, report) =
        crate::report::orbit_ensemble::orbit_ensemble(&scenario, Some(threads), &progress)?;
    clear(&bar);
    let provenance = Provenance::of(&scenario);
    let text = if args.json {
        json_with_provenance(&provenance, &report)?
    } else {
        crate::output::orbit_ensemble::orbit_ensemble_text(&report)
    };
    emit(&text)?;
    if let Some(out) = &args.out {
        crate::output::orbit_ensemble::write_orbit_ensemble(out, &report, &stars, &provenance)?;
        if !args.json {
            emit(&format!("written: {}\n", out.display()))?;
        }
    }
    Ok(())
}
