//! `erasure kick-response [SCENARIO] [--set KEY=VALUE] [--out FILE.h5] [--json] [--direct N]`:
//! the impulse calibrated from test-particle flybys (with `--direct N`, the calibrated D_II
//! estimated directly from N encounters drawn from its integrand). Load, compute
//! (`report::kick_response`), render (JSON with its provenance, or
//! `output::kick_response_table::kick_response_text`), emit, then write the HDF5 file if asked.

use crate::output::stdout::emit;
use crate::provenance::{Provenance, json_with_provenance};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// HDF5 output file. An existing file is refused before the flybys unless --force (a
    /// checkpoint, part or scenario file never).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub force: super::ForceArg,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Instead of the table R(M, b, u): the calibrated D_II estimated directly from N encounters
    /// drawn from the D_II integrand, each flown in both frames (no HDF5 output).
    #[arg(long, value_name = "N", conflicts_with = "out")]
    pub direct: Option<usize>,
}

/// `--direct N`: the direct estimate (`report::direct_calibration`).
fn execute_direct(args: &Args, s: &crate::scenario::Scenario, n: usize) -> anyhow::Result<()> {
    let provenance = Provenance::of(s);
    let pb = super::common::count_bar(2 * n as u64, "flybys");
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let started = std::time::Instant::now();
    let result = crate::report::direct_calibration::direct_calibration(s, n, &tick)?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    if args.json {
        emit(&json_with_provenance(&provenance, &result)?)?;
    } else {
        emit(
            &crate::output::direct_calibration_table::direct_calibration_text(
                &result, &s.source, seconds,
            ),
        )?;
    }
    Ok(())
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    args.force.apply();
    // loaded first, so that the output check knows the scenario file (never the output); the
    // response it measures is not one it uses (`ScenarioArgs::load_measuring`)
    let s = args.scenario.load_measuring()?;
    if let Some(n) = args.direct {
        return execute_direct(&args, &s, n);
    }
    if let Some(path) = &args.out {
        crate::output::h5file::check_writable(path)?;
    }
    let provenance = Provenance::of(&s);
    let k = &s.kick_response;
    // both frames, each at the cell's K and at K/2; refinement rounds add to it
    let total = (4 * k.masses * k.impact_parameters * k.speeds * k.samples) as u64;
    let pb = super::common::count_bar(total, "flybys");
    let tick = || {
        if let Some(p) = &pb {
            p.inc(1)
        }
    };
    let started = std::time::Instant::now();
    let grow = |n: u64| {
        if let Some(p) = &pb {
            p.inc_length(n)
        }
    };
    let result = crate::report::kick_response::kick_response_report(&s, &tick, &grow)?;
    let seconds = started.elapsed().as_secs_f64();
    if let Some(p) = &pb {
        p.finish_and_clear();
    }
    if args.json {
        emit(&json_with_provenance(&provenance, &result)?)?;
    } else {
        emit(&crate::output::kick_response_table::kick_response_text(
            &result, &s.source, seconds,
        ))?;
    }
    if let Some(path) = &args.out {
        crate::output::kick_response_hdf5::write(path, &result.response, &provenance)?;
        if !args.json {
            emit(&format!("Wrote {}\n", path.display()))?;
        }
    }
    Ok(())
}
