//! One part of a job array (`erasure run --star-range A..B --partial PART.h5`): the stars
//! [A, B) of the run, each with the random stream it has in the whole run, their accumulator
//! written to PART.h5 (`output::partial`) for `erasure merge`, which joins the parts into the
//! run's bits (`montecarlo::accumulate`: exact sums).

use super::{DriveError, Observer};
use crate::montecarlo::summary::RunSetup;
use crate::output::h5file;
use crate::scenario::Scenario;
use std::ops::Range;
use std::path::Path;

/// Run the stars `range` of `scenario`'s run on `threads` threads and write their part to
/// `path`. Refused before any work: a scenario with `[rare_events]` (a part runs the ordinary
/// ensemble only), a range that is empty or beyond `[ensemble] stars`, a path that is not a
/// writable place for a part or has too little room. The observer sees one unit per star; a
/// part is not stopped early (it has no state to save: its stars are run again).
pub fn run_part(
    scenario: &Scenario,
    setup: &RunSetup,
    range: Range<u64>,
    path: &Path,
    threads: usize,
    observer: &dyn Observer,
) -> Result<(), DriveError> {
    let stars = setup.spec.stars;
    if scenario.rare_events.is_some() {
        return Err(DriveError::Refused(
            "--star-range: a job-array part runs the ordinary ensemble only; the scenario's [rare_events] section needs a whole `erasure run` (remove the section for the parts)".into(),
        ));
    }
    if !(range.start < range.end && range.end <= stars) {
        return Err(DriveError::Refused(format!(
            "--star-range {}..{}: allowed: 0 <= A < B <= [ensemble] stars = {stars} (stars A to B-1)",
            range.start, range.end
        )));
    }
    h5file::check_output_of(
        path,
        part_size_estimate(scenario, setup),
        h5file::OutputKind::Part,
    )?;
    observer.begin(range.end - range.start, 0);
    let progress = || observer.advance(1);
    let accumulator = crate::report::run::run_range(setup, range, Some(threads), &progress)?;
    crate::output::partial::write_part(
        path,
        &crate::provenance::Provenance::of(scenario),
        &scenario.source,
        stars,
        threads as u64,
        &accumulator,
    )?;
    Ok(())
}

/// A bound on a part file's size, bytes: the resolved scenario and the accumulator's JSON, per
/// output time (mass decades + 1) x 4 power sums of at most 67 limbs of at most 20 digits, and
/// a few hundred bytes of plain numbers.
fn part_size_estimate(scenario: &Scenario, setup: &RunSetup) -> u64 {
    let mass_function = &setup.population.mass_function;
    let decades = (mass_function.mass_max / mass_function.mass_min)
        .log10()
        .ceil()
        .max(1.0) as u64;
    let times = setup.spec.output_times().len() as u64;
    let json_bytes = times * (decades + 2) * 4 * 67 * 21 + 4096;
    h5file::estimated_size(0, 1, json_bytes + scenario.resolved_toml().len() as u64)
}
