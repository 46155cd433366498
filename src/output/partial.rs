//! A part of a job array: the statistics of the stars [A, B) of a run,
//! written by `erasure run --star-range A..B --partial FILE.h5` and read back by
//! `erasure merge`.
//!
//! Layout (HDF5, written atomically by `output::h5file::write_atomically`):
//! - root attributes `command`, `version`, `git_commit`, `seed` (u64), `scenario` (the resolved
//!   TOML): the provenance of every erasure file (`output::h5file::write_provenance_record`);
//! - root attributes `kind` = [`PART_KIND`], `part_format` (u64, [`PART_FORMAT`]),
//!   `scenario_source` (where the scenario came from: a path or "<embedded fiducial>", shown in
//!   the merged run's table), `star_start`, `star_end` (u64: the stars [A, B)), `stars_total`
//!   (u64: `[ensemble] stars`, N), `threads` (u64, the part's worker threads; changes no number);
//! - dataset `accumulator_json` (scalar variable-length UTF-8 string): the part's
//!   `montecarlo::accumulate::EnsembleAccumulator` as serde JSON. The JSON is exact: every
//!   floating sum is an exact superaccumulator serialised as its integer limbs, and the few
//!   plain floats (output times, mass-bin edges, the free-series D and Delta I_half, the largest
//!   kick) are written by serde_json's `float_roundtrip` (shortest decimal that reads back to
//!   the same bits). [`write_part`] checks that the JSON reads back equal to the accumulator
//!   before writing (a NaN, which JSON cannot hold, would fail there, not at the merge); its
//!   attribute `crc32` (u64) is the CRC-32 (IEEE) of the JSON's bytes, so a corrupted part is
//!   refused by name rather than merged.
//!
//! Reading ([`read_part`]) refuses, naming the file: a file HDF5 cannot open (truncated or not
//! HDF5), one without the part attributes (another erasure output, or no erasure file), a
//! `part_format` other than this program's, a CRC mismatch, JSON that does not parse, and a
//! stored range that disagrees with the accumulator's, and an accumulator whose shapes or counts
//! are inconsistent (`EnsembleAccumulator::validate`: a forged part is refused, not merged).

use crate::montecarlo::accumulate::EnsembleAccumulator;
use crate::output::h5file;
use crate::output::h5file::{
    Hdf5WriteError, OutputKind, write_atomically_as, write_provenance_record, write_text_attr,
};
use crate::provenance::Provenance;
use hdf5::types::VarLenUnicode;
use std::ops::Range;
use std::path::Path;

/// The root attribute `kind` of a part file.
pub const PART_KIND: &str = "erasure run part";

/// The layout version of a part file; a part of another layout is refused.
pub const PART_FORMAT: u64 = 1;

/// A part read back: its provenance, the run it belongs to and its accumulator.
#[derive(Clone, Debug)]
pub struct Part {
    pub command: String,
    pub version: String,
    pub git_commit: String,
    pub seed: u64,
    /// The resolved scenario, TOML.
    pub scenario_toml: String,
    /// Where the scenario came from (a path, or "<embedded fiducial>").
    pub scenario_source: String,
    /// `[ensemble] stars` of the whole run.
    pub stars_total: u64,
    /// Worker threads of the part's process.
    pub threads: u64,
    /// The stars [A, B) and their statistics (`accumulator.stars` = A..B).
    pub accumulator: EnsembleAccumulator,
}

impl Part {
    /// The stars of this part.
    pub fn range(&self) -> Range<u64> {
        self.accumulator.stars.clone()
    }
}

/// Why a file is not a readable part.
#[derive(Debug, thiserror::Error)]
pub enum PartError {
    /// Missing, not HDF5, or not opened by HDF5: the whole message, naming the file
    /// (`h5file::open_to_read`).
    #[error("{0}")]
    Unreadable(String),
    /// An HDF5 file without the part's `kind` (a run file, a checkpoint, another file).
    #[error("{path}: not an erasure part: {reason}")]
    NotPart { path: String, reason: String },
    #[error("{path}: not a usable erasure part file: {reason}")]
    Unusable { path: String, reason: String },
}

/// Write the part of `accumulator` (the stars `accumulator.stars` of a run of `stars_total`
/// stars) to `path` with `provenance` (module docs for the layout).
pub fn write_part(
    path: &Path,
    provenance: &Provenance,
    scenario_source: &str,
    stars_total: u64,
    threads: u64,
    accumulator: &EnsembleAccumulator,
) -> Result<(), Hdf5WriteError> {
    let json = serde_json::to_string(accumulator).expect("an accumulator serialises to JSON");
    let back: Result<EnsembleAccumulator, _> = serde_json::from_str(&json);
    if back.as_ref().ok() != Some(accumulator) {
        return Err(Hdf5WriteError::Refused {
            path: path.display().to_string(),
            reason: "the part's accumulator does not read back from its JSON bit for bit (a NaN \
                     or infinity in it?); nothing was written"
                .into(),
        });
    }
    let crc = u64::from(crc32fast::hash(json.as_bytes()));
    let range = accumulator.stars.clone();
    write_atomically_as(path, OutputKind::Part, |file| {
        write_provenance_record(file, provenance)?;
        write_text_attr(file, "kind", PART_KIND)?;
        write_text_attr(file, "scenario_source", scenario_source)?;
        for (name, value) in [
            ("part_format", PART_FORMAT),
            ("star_start", range.start),
            ("star_end", range.end),
            ("stars_total", stars_total),
            ("threads", threads),
            ("crc32", crc),
        ] {
            file.new_attr::<u64>().create(name)?.write_scalar(&value)?;
        }
        crate::output::h5file::write_dataset(
            file,
            "accumulator_json",
            &[],
            &[crate::output::h5file::text(&json)],
            "JSON; internal units (kpc, km/s, M_sun, kpc/(km/s))",
            "the part's ensemble accumulator (power sums, counts and per-star records of its \
             star range) as JSON, read back bit for bit by `erasure merge`",
        )
    })
}

/// Read the part at `path`, refusing (by name) anything that is not a whole part (module docs).
pub fn read_part(path: &Path) -> Result<Part, PartError> {
    let fail = |reason: String| PartError::Unusable {
        path: path.display().to_string(),
        reason,
    };
    let file = h5file::open_to_read(path).map_err(|e| match e {
        h5file::ReadFailure::Unopenable(message) => PartError::Unreadable(message),
        h5file::ReadFailure::Damaged(reason) => fail(reason),
    })?;
    let text_attr = |name: &str| h5file::read_text_attr(&file, name).map_err(fail);
    let u64_attr = |name: &str| h5file::read_u64_attr(&file, name).map_err(fail);
    let not_part = |reason: String| PartError::NotPart {
        path: path.display().to_string(),
        reason,
    };
    let kind = text_attr("kind").map_err(|_| {
        not_part(
            "an HDF5 file without the attribute `kind` = \"erasure run part\" (an `erasure \
             run --out` file?); parts are written by `erasure run --star-range A..B --partial \
             FILE.h5`"
                .into(),
        )
    })?;
    if kind != PART_KIND {
        return Err(not_part(format!(
            "its `kind` is \"{kind}\", not \"{PART_KIND}\""
        )));
    }
    let format = u64_attr("part_format")?;
    if format != PART_FORMAT {
        return Err(fail(format!(
            "part format {format}; this erasure reads format {PART_FORMAT}"
        )));
    }
    let json: VarLenUnicode = file
        .dataset("accumulator_json")
        .and_then(|d| d.read_scalar())
        .map_err(|e| fail(format!("cannot read the dataset `accumulator_json`: {e}")))?;
    let json = json.as_str();
    let crc = u64_attr("crc32")?;
    let actual = u64::from(crc32fast::hash(json.as_bytes()));
    if crc != actual {
        return Err(fail(format!(
            "the accumulator's CRC-32 is {actual:#010x}, the file records {crc:#010x}: the file is corrupted"
        )));
    }
    let accumulator: EnsembleAccumulator = serde_json::from_str(json)
        .map_err(|e| fail(format!("the accumulator's JSON does not parse: {e}")))?;
    // internally consistent (shapes, counts); `erasure merge` then checks it against the
    // scenario's output times, mass bins and free series
    accumulator
        .validate(
            &accumulator.times,
            &accumulator.mass_bin_edges,
            accumulator.free_series,
        )
        .map_err(|e| fail(format!("its accumulator is inconsistent: {e}")))?;
    let (start, end) = (u64_attr("star_start")?, u64_attr("star_end")?);
    if accumulator.stars != (start..end) {
        return Err(fail(format!(
            "its attributes say stars {start}..{end}, its accumulator holds {:?}",
            accumulator.stars
        )));
    }
    Ok(Part {
        command: text_attr("command")?,
        version: text_attr("version")?,
        git_commit: text_attr("git_commit")?,
        seed: u64_attr("seed")?,
        scenario_toml: text_attr("scenario")?,
        scenario_source: text_attr("scenario_source")?,
        stars_total: u64_attr("stars_total")?,
        threads: u64_attr("threads")?,
        accumulator,
    })
}
