//! The checkpoint file of `erasure orbits --checkpoint FILE` (`drive::orbits`): the stars of
//! the orbit ensemble finished so far, whole, with the provenance and the flags the run was
//! started with, so that `erasure resume FILE` needs nothing else. A star's orbit depends only
//! on the seed and its index (`montecarlo::orbits`), so the unfinished stars are simply run
//! afresh and the ensemble is the uninterrupted one bit for bit.
//!
//! Layout (HDF5, written atomically: the previous checkpoint stays whole under FILE until the
//! new one is complete and renamed over it):
//! - root attributes `command`, `version`, `git_commit`, `seed` (u64), `scenario` (the
//!   resolved TOML): the provenance of every erasure file;
//! - root attributes `kind` = [`ORBIT_CHECKPOINT_KIND`], `checkpoint_format` (u64,
//!   [`ORBIT_CHECKPOINT_FORMAT`]), `scenario_source`, `run_out` (the `--out` path made
//!   absolute, "" if none), `run_json` (u64, 0/1), `checkpoint_every_stars` (u64),
//!   `stars_total` (u64), `stars_done` (u64), `crc32` (u64: the CRC-32 of every other
//!   attribute, name and value, and of the dataset's bytes, in that order);
//! - dataset `stars_json` (string): the finished stars (`montecarlo::orbits::OrbitStar`, in
//!   star order) as JSON, exact (floats are written round-trip).
//!
//! Checks on reading, in order: HDF5 opens it, `kind`, `checkpoint_format`, `version` and
//! `git_commit` equal to this program's (another build may integrate differently), every
//! attribute present, the CRC, then the stars (indices below `stars_total`, each once).
//!
//! Size: about 60 bytes of JSON per star and output time (33 output times: ~2 kB a star).

use crate::montecarlo::orbits::OrbitStar;
use crate::output::checkpoint::{CheckpointError, hash_attributes, provenance_attributes};
use crate::output::h5file::{self, Hdf5WriteError, OutputKind, text, write_text_attr};
use crate::provenance::Provenance;
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};

/// The root attribute `kind` of an orbit-ensemble checkpoint.
pub const ORBIT_CHECKPOINT_KIND: &str = "erasure orbits checkpoint";

/// The layout version; another is refused.
pub const ORBIT_CHECKPOINT_FORMAT: u64 = 1;

/// The flags an orbit ensemble with checkpoints was started with.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitFlags {
    /// `--out`, absolute.
    pub out: Option<PathBuf>,
    pub json: bool,
    /// `--checkpoint-every-stars`: finished stars between saves.
    pub every_stars: u64,
}

/// An orbit checkpoint read back.
#[derive(Clone, Debug)]
pub struct OrbitCheckpoint {
    pub command: String,
    pub seed: u64,
    pub scenario_toml: String,
    pub scenario_source: String,
    pub flags: OrbitFlags,
    pub stars_total: u64,
    /// The finished stars, in star order.
    pub stars: Vec<OrbitStar>,
}

/// Estimated bytes of a checkpoint of `stars` stars at `times` output times.
pub fn estimated_size(stars: u64, times: u64, scenario_bytes: u64) -> u64 {
    8192 + scenario_bytes + stars * (400 + 60 * times)
}

/// The root attribute `kind` of the HDF5 file at `path` (None: not HDF5, unreadable, or
/// without it).
pub fn kind_of(path: &Path) -> Option<String> {
    if !h5file::starts_as_hdf5(path) {
        return None;
    }
    let file = h5file::open_to_read(path).ok()?;
    h5file::read_text_attr(&file, "kind").ok()
}

/// Is the file at `path` an orbit checkpoint (its `kind`)? False for anything unreadable.
pub fn is_orbit_checkpoint(path: &Path) -> bool {
    kind_of(path).is_some_and(|k| k == ORBIT_CHECKPOINT_KIND)
}

struct Content {
    text_attrs: Vec<(&'static str, String)>,
    u64_attrs: Vec<(&'static str, u64)>,
    stars_json: String,
}

fn content_crc(c: &Content) -> u64 {
    let mut h = crc32fast::Hasher::new();
    hash_attributes(&mut h, &c.text_attrs, &c.u64_attrs);
    h.update(c.stars_json.as_bytes());
    u64::from(h.finalize())
}

/// Write the checkpoint of the finished `stars` (star order) to `path` (module docs).
pub fn write_orbit_checkpoint(
    path: &Path,
    provenance: &Provenance,
    scenario_source: &str,
    flags: &OrbitFlags,
    stars_total: u64,
    stars: &[OrbitStar],
) -> Result<(), Hdf5WriteError> {
    let content = Content {
        text_attrs: provenance_attributes(
            provenance,
            ORBIT_CHECKPOINT_KIND,
            scenario_source,
            flags.out.as_ref(),
        ),
        u64_attrs: vec![
            ("seed", provenance.seed),
            ("checkpoint_format", ORBIT_CHECKPOINT_FORMAT),
            ("run_json", flags.json as u64),
            ("checkpoint_every_stars", flags.every_stars),
            ("stars_total", stars_total),
            ("stars_done", stars.len() as u64),
        ],
        stars_json: serde_json::to_string(stars).expect("orbit stars serialise to JSON"),
    };
    let crc = content_crc(&content);
    h5file::write_atomically_as(path, OutputKind::Checkpoint, |file| {
        for (name, value) in &content.text_attrs {
            write_text_attr(file, name, value)?;
        }
        for (name, value) in content.u64_attrs.iter().chain([&("crc32", crc)]) {
            file.new_attr::<u64>().create(*name)?.write_scalar(value)?;
        }
        let ds = file
            .new_dataset::<VarLenUnicode>()
            .shape(())
            .create("stars_json")?;
        ds.write_scalar(&text(&content.stars_json))?;
        write_text_attr(
            &ds,
            "description",
            "the finished stars of the orbit ensemble (montecarlo::orbits::OrbitStar), star order",
        )?;
        write_text_attr(
            &ds,
            "units",
            "JSON; internal units (kpc, km/s, kpc/(km/s)); actions kpc km/s",
        )
    })
}

/// Read the orbit checkpoint at `path`, refusing (by name) anything but a whole one written by
/// this program (module docs).
pub fn read_orbit_checkpoint(path: &Path) -> Result<OrbitCheckpoint, CheckpointError> {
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
    let kind = text_attr("kind").map_err(|_| CheckpointError::NotCheckpoint {
        path: path.display().to_string(),
        reason: format!("an HDF5 file without the attribute `kind` = \"{ORBIT_CHECKPOINT_KIND}\""),
    })?;
    if kind != ORBIT_CHECKPOINT_KIND {
        return Err(CheckpointError::NotCheckpoint {
            path: path.display().to_string(),
            reason: format!("its `kind` is \"{kind}\", not \"{ORBIT_CHECKPOINT_KIND}\""),
        });
    }
    let format = u64_attr("checkpoint_format")?;
    if format != ORBIT_CHECKPOINT_FORMAT {
        return Err(fail(format!(
            "checkpoint format {format}; this erasure reads format {ORBIT_CHECKPOINT_FORMAT}"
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
    let json: VarLenUnicode = file
        .dataset("stars_json")
        .and_then(|d| d.read_scalar())
        .map_err(|e| fail(format!("cannot read `stars_json`: {e}")))?;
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
            ("run_json", u64_attr("run_json")?),
            (
                "checkpoint_every_stars",
                u64_attr("checkpoint_every_stars")?,
            ),
            ("stars_total", u64_attr("stars_total")?),
            ("stars_done", u64_attr("stars_done")?),
        ],
        stars_json: json.as_str().to_string(),
    };
    let crc = u64_attr("crc32")?;
    let actual = content_crc(&content);
    if crc != actual {
        return Err(fail(format!(
            "its content's CRC-32 is {actual:#010x}, the file records {crc:#010x}: the file is \
             corrupted"
        )));
    }
    let stars: Vec<OrbitStar> = serde_json::from_str(&content.stars_json)
        .map_err(|e| fail(format!("its `stars_json` does not parse: {e}")))?;
    let text_of = |name: &str| {
        content
            .text_attrs
            .iter()
            .find(|(n, _)| *n == name)
            .map_or_else(String::new, |(_, v)| v.clone())
    };
    let u64_of = |name: &str| {
        content
            .u64_attrs
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(0, |(_, v)| *v)
    };
    let (stars_total, done) = (u64_of("stars_total"), u64_of("stars_done"));
    if done != stars.len() as u64
        || stars.windows(2).any(|w| w[0].index >= w[1].index)
        || stars.last().is_some_and(|s| s.index >= stars_total)
    {
        return Err(fail(format!(
            "its stars are not {done} distinct stars of {stars_total} in star order"
        )));
    }
    let out = text_of("run_out");
    Ok(OrbitCheckpoint {
        command: text_of("command"),
        seed: u64_of("seed"),
        scenario_toml: text_of("scenario"),
        scenario_source: text_of("scenario_source"),
        flags: OrbitFlags {
            out: (!out.is_empty()).then(|| PathBuf::from(out)),
            json: u64_of("run_json") != 0,
            every_stars: u64_of("checkpoint_every_stars"),
        },
        stars_total,
        stars,
    })
}
