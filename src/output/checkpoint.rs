//! The checkpoint file of `erasure run --checkpoint FILE`: the whole state of
//! a time-major run (`montecarlo::checkpoint::RunState`: every star's state and random stream,
//! how far each star has got, the accumulator of what they have recorded) with the provenance
//! and the flags the run was started with, so that `erasure resume FILE` needs nothing else.
//!
//! Layout (HDF5, written atomically by `output::h5file::write_atomically`: the previous
//! checkpoint stays whole under FILE until the new one is complete and renamed over it):
//! - root attributes `command`, `version`, `git_commit`, `seed` (u64), `scenario` (the resolved
//!   TOML): the provenance of every erasure file;
//! - root attributes `kind` = [`CHECKPOINT_KIND`], `checkpoint_format` (u64,
//!   [`CHECKPOINT_FORMAT`]), `scenario_source` (the scenario's path or "<embedded fiducial>"),
//!   `run_out` (the `--out` path made absolute, "" if none), `run_per_star`, `run_json` (u64,
//!   0/1), `checkpoint_every_gyr` (f64, Gyr), `stars_total` (u64), `output_times` (u64),
//!   `reached` (u64: output times every star has recorded), `time_reached_gyr` (f64, Gyr: the
//!   time of that output, 0 if none), `crc32` (u64, below);
//! - dataset `star_f64` (stars x 12, f64, internal units), columns (attribute `columns`):
//!   initial theta, initial x, time, theta, x, kick sum X, escape time (NaN if not escaped), next
//!   encounter time, and the largest kick's mass (M_sun), impact parameter (kpc), speed (km/s)
//!   and Delta I (kpc km/s);
//! - dataset `star_u64` (stars x 9, u64): output times reached, encounters, escaped, escaped by
//!   a single kick, untrapped (0/1), and the star's PCG-64 state and increment as (high, low)
//!   64-bit words (`rand_pcg::Lcg128Xsl64`: 128-bit LCG state and odd increment);
//! - dataset `star_bin_sums` (stars x mass bins, f64, kpc km/s): X per mass bin;
//! - dataset `accumulator_json` (string): the records accumulator as serde JSON, exact (its sums
//!   are integer limbs; plain floats are written round-trip).
//!
//! Integrity: `crc32` is the CRC-32 (IEEE, crc32fast) of every other attribute (name and value)
//! and every dataset's bytes, in a fixed order ([`content_crc`]), so a flipped byte anywhere in
//! the content, including the scenario text, is refused by name; a truncated file is refused
//! because HDF5 cannot open or read it. Checks in [`read_checkpoint`], in order: HDF5 opens
//! it, `kind`, `checkpoint_format`, `version` and `git_commit` equal to this program's (a
//! checkpoint continues only with the program that wrote it: another build may draw or sum
//! differently, and bit-identity would be lost silently), every attribute and dataset present
//! with its shape, then the CRC. The caller then checks the state against the scenario
//! (`RunState::validate`).
//!
//! Size: 8 x (12 + 9 + mass bins) bytes per star (208 with the fiducial 5 bins; uncompressed)
//! plus the accumulator's JSON and the scenario text (1e5 fiducial stars: 20.9 MB).

use crate::montecarlo::accumulate::EnsembleAccumulator;
use crate::montecarlo::checkpoint::{Flight, RunState};
use crate::montecarlo::encounter::Encounter;
use crate::montecarlo::star::StarState;
use crate::output::h5file;
use crate::output::h5file::{
    Hdf5WriteError, OutputKind, text, write_atomically_as, write_provenance_record, write_text_attr,
};
use crate::provenance::Provenance;
use crate::rng::Pcg64;
use hdf5::types::VarLenUnicode;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The root attribute `kind` of a checkpoint.
pub const CHECKPOINT_KIND: &str = "erasure run checkpoint";

/// The layout version of a checkpoint; another is refused.
pub const CHECKPOINT_FORMAT: u64 = 1;

const F64_COLUMNS: [&str; 12] = [
    "initial_theta",
    "initial_x_kpc_km_s",
    "time",
    "theta",
    "x_kpc_km_s",
    "kick_sum_kpc_km_s",
    "escape_time",
    "next_encounter_time",
    "largest_kick_mass_msun",
    "largest_kick_impact_parameter_kpc",
    "largest_kick_speed_km_s",
    "largest_kick_delta_i_kpc_km_s",
];

const U64_COLUMNS: [&str; 9] = [
    "reached_output_times",
    "encounters",
    "escaped",
    "escaped_by_single_kick",
    "untrapped",
    "rng_state_high",
    "rng_state_low",
    "rng_increment_high",
    "rng_increment_low",
];

/// The flags a checkpointed run was started with.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFlags {
    /// `--out`, absolute.
    pub out: Option<PathBuf>,
    pub per_star: bool,
    pub json: bool,
    /// `--checkpoint-every-gyr`, Gyr of simulated time.
    pub every_gyr: f64,
}

/// A checkpoint read back.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub command: String,
    pub seed: u64,
    /// The resolved scenario, TOML.
    pub scenario_toml: String,
    pub scenario_source: String,
    pub flags: RunFlags,
    pub state: RunState,
}

/// Why a file is not a usable checkpoint.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Missing, not HDF5, or not opened by HDF5: the whole message, naming the file
    /// (`h5file::open_to_read`).
    #[error("{0}")]
    Unreadable(String),
    /// An HDF5 file without the checkpoint's `kind` (another erasure output, another file).
    #[error("{path}: not an erasure checkpoint: {reason}")]
    NotCheckpoint { path: String, reason: String },
    #[error("{path}: not a usable erasure checkpoint: {reason}")]
    Unusable { path: String, reason: String },
}

/// The 128-bit fields of `rand_pcg::Lcg128Xsl64`, as its serde form names them.
#[derive(Serialize, Deserialize)]
struct PcgWords {
    state: u128,
    increment: u128,
}

/// A stream's state as (state high, state low, increment high, increment low) words, through
/// its serde form (the generator does not expose its fields otherwise).
fn rng_words(rng: &Pcg64) -> [u64; 4] {
    let json = serde_json::to_string(rng).expect("a Pcg64 serialises");
    let w: PcgWords = serde_json::from_str(&json).expect("a Pcg64 is two u128 fields");
    [
        (w.state >> 64) as u64,
        w.state as u64,
        (w.increment >> 64) as u64,
        w.increment as u64,
    ]
}

fn rng_from_words(w: &[u64]) -> Pcg64 {
    let words = PcgWords {
        state: (u128::from(w[0]) << 64) | u128::from(w[1]),
        increment: (u128::from(w[2]) << 64) | u128::from(w[3]),
    };
    let json = serde_json::to_string(&words).expect("two u128 serialise");
    serde_json::from_str(&json).expect("the serde form of a Pcg64")
}

/// Everything in a checkpoint but its CRC, in memory.
struct Content {
    text_attrs: Vec<(&'static str, String)>,
    u64_attrs: Vec<(&'static str, u64)>,
    f64_attrs: Vec<(&'static str, f64)>,
    star_f64: Vec<f64>,
    star_u64: Vec<u64>,
    bin_sums: Vec<f64>,
    bins: usize,
    accumulator_json: String,
}

/// The text and u64 attributes of a checkpoint into its CRC, as name, NUL, value (text bytes
/// then NUL, or little-endian u64): the part both checkpoint formats (a run's and an orbit
/// ensemble's, `output::orbit_checkpoint`) hash alike.
pub(super) fn hash_attributes(
    h: &mut crc32fast::Hasher,
    text_attrs: &[(&'static str, String)],
    u64_attrs: &[(&'static str, u64)],
) {
    for (name, value) in text_attrs {
        h.update(name.as_bytes());
        h.update(&[0]);
        h.update(value.as_bytes());
        h.update(&[0]);
    }
    for (name, value) in u64_attrs {
        h.update(name.as_bytes());
        h.update(&[0]);
        h.update(&value.to_le_bytes());
    }
}

/// The text attributes every checkpoint opens with, in this order: the provenance (command,
/// version, git commit, scenario), its `kind`, the scenario's source and the run's `--out`
/// (empty without one).
pub(super) fn provenance_attributes(
    provenance: &Provenance,
    kind: &str,
    scenario_source: &str,
    out: Option<&PathBuf>,
) -> Vec<(&'static str, String)> {
    vec![
        ("command", provenance.command.clone()),
        ("version", provenance.version.to_string()),
        ("git_commit", provenance.git_commit.to_string()),
        ("scenario", provenance.scenario_toml.clone()),
        ("kind", kind.to_string()),
        ("scenario_source", scenario_source.to_string()),
        (
            "run_out",
            out.map_or(String::new(), |p| p.display().to_string()),
        ),
    ]
}

/// The CRC-32 of a checkpoint's content: every attribute as name, NUL, value (text bytes, or
/// little-endian u64 / f64 bits), then the datasets' little-endian bytes in the order
/// `star_f64`, `star_u64`, `star_bin_sums`, `accumulator_json`.
fn content_crc(c: &Content) -> u64 {
    let mut h = crc32fast::Hasher::new();
    hash_attributes(&mut h, &c.text_attrs, &c.u64_attrs);
    for (name, value) in &c.f64_attrs {
        h.update(name.as_bytes());
        h.update(&[0]);
        h.update(&value.to_bits().to_le_bytes());
    }
    for x in c.star_f64.iter().chain(&c.bin_sums) {
        h.update(&x.to_bits().to_le_bytes());
    }
    for x in &c.star_u64 {
        h.update(&x.to_le_bytes());
    }
    h.update(c.accumulator_json.as_bytes());
    u64::from(h.finalize())
}

/// Write the checkpoint of `state` to `path` (module docs for the layout).
pub fn write_checkpoint(
    path: &Path,
    provenance: &Provenance,
    scenario_source: &str,
    flags: &RunFlags,
    state: &RunState,
) -> Result<(), Hdf5WriteError> {
    let n = state.flights.len();
    let bins = state.records.mass_bin_edges.len().saturating_sub(1);
    let mut star_f64 = Vec::with_capacity(n * F64_COLUMNS.len());
    let mut star_u64 = Vec::with_capacity(n * U64_COLUMNS.len());
    let mut bin_sums = Vec::with_capacity(n * bins);
    for f in &state.flights {
        let s = &f.state;
        let k = &s.largest_kick;
        star_f64.extend_from_slice(&[
            f.initial.0,
            f.initial.1,
            s.time,
            s.theta,
            s.x,
            s.kick_sum,
            s.escape_time.unwrap_or(f64::NAN),
            s.next_encounter,
            k.mass,
            k.impact_parameter,
            k.speed,
            k.delta_i,
        ]);
        star_u64.extend_from_slice(&[
            f.reached as u64,
            s.encounters,
            s.escaped as u64,
            s.escaped_by_single_kick as u64,
            s.untrapped as u64,
        ]);
        star_u64.extend_from_slice(&rng_words(&s.rng));
        bin_sums.extend_from_slice(&s.bin_sums);
    }
    let accumulator_json =
        serde_json::to_string(&state.records).expect("an accumulator serialises to JSON");
    let reached = state.reached();
    let time_reached = if reached == 0 {
        0.0
    } else {
        crate::units::to_gyr(state.records.times[reached - 1])
    };
    let content = Content {
        text_attrs: provenance_attributes(
            provenance,
            CHECKPOINT_KIND,
            scenario_source,
            flags.out.as_ref(),
        ),
        u64_attrs: vec![
            ("seed", provenance.seed),
            ("checkpoint_format", CHECKPOINT_FORMAT),
            ("run_per_star", flags.per_star as u64),
            ("run_json", flags.json as u64),
            ("stars_total", n as u64),
            ("output_times", state.records.times.len() as u64),
            ("reached", reached as u64),
        ],
        f64_attrs: vec![
            ("checkpoint_every_gyr", flags.every_gyr),
            ("time_reached_gyr", time_reached),
        ],
        star_f64,
        star_u64,
        bin_sums,
        bins,
        accumulator_json,
    };
    let crc = content_crc(&content);
    write_atomically_as(path, OutputKind::Checkpoint, |file| {
        write_provenance_record(file, provenance)?;
        for (name, value) in &content.text_attrs[4..] {
            write_text_attr(file, name, value)?;
        }
        for (name, value) in &content.u64_attrs[1..] {
            file.new_attr::<u64>().create(*name)?.write_scalar(value)?;
        }
        file.new_attr::<u64>().create("crc32")?.write_scalar(&crc)?;
        for (name, value) in &content.f64_attrs {
            file.new_attr::<f64>().create(*name)?.write_scalar(value)?;
        }
        // every dataset carries `units` and `description` (the HDF5 layout convention); these
        // attributes describe the datasets and are not part of the CRC'd content
        let columns = |ds: &hdf5::Dataset, names: &[&str], units: &str| {
            write_text_attr(ds, "columns", &names.join(" "))?;
            write_text_attr(
                ds,
                "description",
                "one row per star of the run's state, columns as named by `columns`",
            )?;
            write_text_attr(ds, "units", units)
        };
        let ds = file
            .new_dataset::<f64>()
            .shape([n, F64_COLUMNS.len()])
            .create("star_f64")?;
        ds.write_raw(&content.star_f64)?;
        columns(
            &ds,
            &F64_COLUMNS,
            "internal: kpc, km/s, M_sun, time kpc/(km/s), angles rad",
        )?;
        let ds = file
            .new_dataset::<u64>()
            .shape([n, U64_COLUMNS.len()])
            .create("star_u64")?;
        ds.write_raw(&content.star_u64)?;
        columns(&ds, &U64_COLUMNS, "counts, 0/1 flags, 64-bit words")?;
        let ds = file
            .new_dataset::<f64>()
            .shape([n, content.bins])
            .create("star_bin_sums")?;
        ds.write_raw(&content.bin_sums)?;
        write_text_attr(&ds, "units", "kpc km/s")?;
        write_text_attr(
            &ds,
            "description",
            "per star, its kick sums per mass bin so far",
        )?;
        let ds = file
            .new_dataset::<VarLenUnicode>()
            .shape(())
            .create("accumulator_json")?;
        ds.write_scalar(&text(&content.accumulator_json))?;
        write_text_attr(
            &ds,
            "description",
            "the ensemble accumulator of the output times recorded so far, as JSON",
        )?;
        write_text_attr(
            &ds,
            "units",
            "JSON; internal units (kpc, km/s, M_sun, kpc/(km/s))",
        )
    })
}

/// Read the checkpoint at `path`, refusing (by name) anything but a whole checkpoint written
/// by this program (module docs).
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let fail = |reason: String| CheckpointError::Unusable {
        path: path.display().to_string(),
        reason,
    };
    let file = h5file::open_to_read(path).map_err(|e| match e {
        h5file::ReadFailure::Unopenable(message) => CheckpointError::Unreadable(message),
        h5file::ReadFailure::Damaged(reason) => fail(reason),
    })?;
    let text_attr = |name: &str| h5file::read_text_attr(&file, name).map_err(fail);
    let u64_attr = |name: &str| h5file::read_u64_attr(&file, name).map_err(fail);
    let f64_attr = |name: &str| h5file::read_f64_attr(&file, name).map_err(fail);
    let not_checkpoint = |reason: String| CheckpointError::NotCheckpoint {
        path: path.display().to_string(),
        reason,
    };
    let kind = text_attr("kind").map_err(|_| {
        not_checkpoint(
            "an HDF5 file without the attribute `kind` = \"erasure run checkpoint\"; \
             checkpoints are written by `erasure run --checkpoint FILE`"
                .into(),
        )
    })?;
    if kind != CHECKPOINT_KIND {
        return Err(not_checkpoint(format!(
            "its `kind` is \"{kind}\", not \"{CHECKPOINT_KIND}\""
        )));
    }
    let format = u64_attr("checkpoint_format")?;
    if format != CHECKPOINT_FORMAT {
        return Err(fail(format!(
            "checkpoint format {format}; this erasure reads format {CHECKPOINT_FORMAT}"
        )));
    }
    for (name, what, program) in [
        ("version", "version", crate::provenance::VERSION),
        ("git_commit", "git commit", crate::provenance::git_commit()),
    ] {
        let value = text_attr(name)?;
        if value != program {
            return Err(fail(format!(
                "written by erasure {what} {value}; this erasure is {what} {program}: a \
                 checkpoint continues only with the program that wrote it (bit-identity)"
            )));
        }
    }
    let n = u64_attr("stars_total")? as usize;
    let read = |name: &str, columns: Option<usize>| -> Result<hdf5::Dataset, CheckpointError> {
        let ds = file
            .dataset(name)
            .map_err(|e| fail(format!("no dataset `{name}`: {e}")))?;
        if let Some(c) = columns
            && ds.shape() != [n, c]
        {
            return Err(fail(format!(
                "its dataset `{name}` has shape {:?}, expected [{n}, {c}]",
                ds.shape()
            )));
        }
        Ok(ds)
    };
    let bins_ds = read("star_bin_sums", None)?;
    let bins = match bins_ds.shape()[..] {
        [rows, bins] if rows == n => bins,
        ref other => {
            return Err(fail(format!(
                "its dataset `star_bin_sums` has shape {other:?}, expected [{n}, mass bins]"
            )));
        }
    };
    let data_error = |name: &str, e: hdf5::Error| fail(format!("cannot read `{name}`: {e}"));
    let star_f64 = read("star_f64", Some(F64_COLUMNS.len()))?
        .read_raw::<f64>()
        .map_err(|e| data_error("star_f64", e))?;
    let star_u64 = read("star_u64", Some(U64_COLUMNS.len()))?
        .read_raw::<u64>()
        .map_err(|e| data_error("star_u64", e))?;
    let bin_sums = bins_ds
        .read_raw::<f64>()
        .map_err(|e| data_error("star_bin_sums", e))?;
    let json: VarLenUnicode = read("accumulator_json", None)?
        .read_scalar()
        .map_err(|e| data_error("accumulator_json", e))?;
    let content = Content {
        text_attrs: vec![
            ("command", text_attr("command")?),
            ("version", text_attr("version")?),
            ("git_commit", text_attr("git_commit")?),
            ("scenario", text_attr("scenario")?),
            ("kind", kind),
            ("scenario_source", text_attr("scenario_source")?),
            ("run_out", text_attr("run_out")?),
        ],
        u64_attrs: vec![
            ("seed", u64_attr("seed")?),
            ("checkpoint_format", format),
            ("run_per_star", u64_attr("run_per_star")?),
            ("run_json", u64_attr("run_json")?),
            ("stars_total", n as u64),
            ("output_times", u64_attr("output_times")?),
            ("reached", u64_attr("reached")?),
        ],
        f64_attrs: vec![
            ("checkpoint_every_gyr", f64_attr("checkpoint_every_gyr")?),
            ("time_reached_gyr", f64_attr("time_reached_gyr")?),
        ],
        star_f64,
        star_u64,
        bin_sums,
        bins,
        accumulator_json: json.as_str().to_string(),
    };
    let crc = u64_attr("crc32")?;
    let actual = content_crc(&content);
    if crc != actual {
        return Err(fail(format!(
            "its content's CRC-32 is {actual:#010x}, the file records {crc:#010x}: the file is \
             corrupted"
        )));
    }
    let records: EnsembleAccumulator = serde_json::from_str(&content.accumulator_json)
        .map_err(|e| fail(format!("the accumulator's JSON does not parse: {e}")))?;
    let flights = (0..n)
        .map(|i| {
            let r = &content.star_f64[i * F64_COLUMNS.len()..(i + 1) * F64_COLUMNS.len()];
            let u = &content.star_u64[i * U64_COLUMNS.len()..(i + 1) * U64_COLUMNS.len()];
            let escaped = u[2] != 0;
            Flight {
                initial: (r[0], r[1]),
                reached: u[0] as usize,
                state: StarState {
                    index: i as u64,
                    time: r[2],
                    theta: r[3],
                    x: r[4],
                    kick_sum: r[5],
                    escaped,
                    escape_time: escaped.then_some(r[6]),
                    escaped_by_single_kick: u[3] != 0,
                    untrapped: u[4] != 0,
                    largest_kick: Encounter {
                        mass: r[8],
                        impact_parameter: r[9],
                        speed: r[10],
                        delta_i: r[11],
                    },
                    bin_sums: content.bin_sums[i * bins..(i + 1) * bins].to_vec(),
                    encounters: u[1],
                    next_encounter: r[7],
                    rng: rng_from_words(&u[5..9]),
                    // rare events' forced kicks: a checkpointed run has none (refused with
                    // `[rare_events]` by `erasure run`)
                    forced: Vec::new(),
                },
            }
        })
        .collect();
    let text = |name: &str| {
        content
            .text_attrs
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.clone())
            .unwrap_or_default()
    };
    let out = text("run_out");
    Ok(Checkpoint {
        command: text("command"),
        seed: content.u64_attrs[0].1,
        scenario_toml: text("scenario"),
        scenario_source: text("scenario_source"),
        flags: RunFlags {
            out: (!out.is_empty()).then(|| PathBuf::from(out)),
            per_star: content.u64_attrs[2].1 != 0,
            json: content.u64_attrs[3].1 != 0,
            every_gyr: content.f64_attrs[0].1,
        },
        state: RunState { flights, records },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn a_stream_continues_bit_for_bit_through_its_words() {
        let mut a = crate::rng::star_stream(11, 5);
        for _ in 0..7 {
            a.next_u64();
        }
        let words = rng_words(&a);
        let mut b = rng_from_words(&words);
        assert_eq!(rng_words(&b), words);
        let next: Vec<u64> = (0..5).map(|_| a.next_u64()).collect();
        assert_eq!(next, (0..5).map(|_| b.next_u64()).collect::<Vec<_>>());
        // the increment of a PCG stream is odd (2 * stream + 1)
        assert_eq!(words[3] & 1, 1);
    }
}
