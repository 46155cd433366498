//! Which response table R(M, b, u) a scenario with `[subhaloes] response = "calibrated"` scales
//! its kicks by (docs/design.md 2.7). A table of `erasure kick-response` is measured from the
//! orbits of one host and holds for that host only, so a scenario uses a table only when the
//! host its provenance records equals the scenario's own: the file of `[subhaloes]
//! response_table`, or else the shipped table of that host ([`SHIPPED`]). Anything else is
//! refused when the scenario is loaded, with the keys that differ.
//!
//! # The host
//!
//! What the measurement of R depends on ([`host_differences`]), compared between the table's
//! recorded scenario (the resolved TOML of its provenance) and the scenario's resolved record:
//!
//! - every `[galaxy]` key (the halo the star orbits in);
//! - `[bar]` `model` and `pattern_speed_km_s_kpc`; with `model = "analytic"` its `strength`,
//!   `scale_length_kpc`, `normalisation` and `vertical_taper_kpc` (the 3-D orbits feel the
//!   taper); with `model = "ferrers"` the four `ferrers_*` keys. The other model's keys enter
//!   neither the orbits of `kick-response` (`Scenario::host_galaxy`) nor the resonance the
//!   calibrated D_II integrates over, so they are not compared;
//! - every `[resonance]` key (the D_II that R scales is that resonance's);
//! - `[subhaloes]` `profile`, `scale_radius_at_1e8_kpc` and `scale_radius_factor` (the profile and
//!   r_s(M)), `velocity_dispersion_km_s` and `star_speed_km_s` (the speed law, whose quantiles are
//!   the table's speeds and whose Fisher law draws the directions of u). No profile has keys of
//!   its own: the Einasto keys shape P(r), the encounters' weight, not one encounter's response;
//! - `[kick_response] speed_offset_km_s` (the star's speed).
//!
//! Not the host: the table's grid, samples, tolerance and crossing times (how R was measured,
//! not what it is), and the keys that only weigh the encounters (mass function, density, b_max,
//! P(r)): R is per encounter.
//!
//! Values are compared resolved (defaults that follow other keys, such as v_* = v_c(r_res),
//! as they resolved): numbers equal within 1e-12 relative (another build may round the last
//! digit of a derived default differently), text exactly, a key absent from both records
//! (`vertical_taper_kpc` of an untapered bar) equal.
//!
//! # Paths
//!
//! `response_table` is relative to the scenario file's directory when it is written in a file,
//! to the working directory when it is given with `--set`; loading makes it absolute
//! ([`anchor`]), so the resolved record every output carries names the file wherever it is read
//! again (`erasure resume`, `erasure merge`).
//!
//! `erasure kick-response`, which measures a table and uses none, loads its scenario with
//! `response` and `response_table` set aside (`scenario::load_measuring`), so that it runs on
//! the scenario a refusal here told the user to measure a table for.

use super::error::KeyError;
use super::{RawScenario, ResponseModel, Scenario};
use crate::subhalo::response::ResponseTable;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// A table shipped with the program: where it lives in the repository and its text (the
/// `erasure kick-response SCENARIO --json` output of its host's scenario, with its provenance;
/// validation/README_kicks.md).
#[derive(Clone, Copy, Debug)]
pub struct ShippedTable {
    pub path: &'static str,
    pub json: &'static str,
}

/// `shipped!("NAME")`: the table `data/kick_response_NAME.json`, compiled in.
macro_rules! shipped {
    ($name:literal) => {
        ShippedTable {
            path: concat!("data/kick_response_", $name, ".json"),
            json: include_str!(concat!("../../data/kick_response_", $name, ".json")),
        }
    };
}

/// Every shipped table, each chosen by the scenarios whose host equals its own. A new host's
/// table is one line here once its file is in `data/`.
pub const SHIPPED: &[ShippedTable] = &[
    // the embedded fiducial scenario's host: the analytic bar, normalised at co-rotation
    shipped!("analytic"),
];

/// Where a scenario's table came from, as the outputs that use it report it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TableSource {
    /// `"shipped"` (chosen by the host) or `"file"` (`subhaloes.response_table`).
    pub kind: &'static str,
    /// The shipped table's path in the repository, or the file's absolute path.
    pub path: String,
    /// The git commit of the program that measured the table, from its provenance.
    pub git_commit: String,
    /// The seed it was measured with, from its provenance.
    pub seed: u64,
}

impl TableSource {
    /// One line for text outputs.
    pub fn describe(&self) -> String {
        let what = match self.kind {
            "shipped" => "the shipped table",
            _ => "the table file (subhaloes.response_table)",
        };
        format!(
            "{what} {}, measured by erasure at git commit {}, seed {}",
            self.path, self.git_commit, self.seed
        )
    }
}

/// A scenario's response table and where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedTable {
    pub table: ResponseTable,
    pub source: TableSource,
}

/// One host key on which a table and a scenario differ, with both values as TOML
/// (`(absent)` where a record has no value).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HostDifference {
    pub key: String,
    pub table: String,
    pub scenario: String,
}

/// What a table file holds: the table and its provenance.
struct Record {
    table: ResponseTable,
    scenario_toml: String,
    git_commit: String,
    seed: u64,
}

/// The largest `--json` table file read, bytes: the fiducial one is 0.25 MB (64 samples in
/// each of 150 cells); 256 MiB holds a grid of 100 x 100 x 100 cells with their fits, while a
/// path to /dev/zero fails after reading it instead of filling the memory.
pub const MAX_TABLE_JSON_BYTES: u64 = 256 * 1024 * 1024;

/// The value of `section.key` in a TOML record.
fn value<'a>(record: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let (section, name) = key.split_once('.')?;
    record.get(section)?.as_table()?.get(name)
}

fn same(a: Option<&toml::Value>, b: Option<&toml::Value>) -> bool {
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => match (number(a), number(b)) {
            (Some(x), Some(y)) => x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
            _ => a == b,
        },
        _ => false,
    }
}

fn shown(v: Option<&toml::Value>) -> String {
    v.map_or("(absent)".to_string(), toml::Value::to_string)
}

/// The host keys (module docs) of a table recorded as `table` for a scenario resolved as
/// `scenario`, in the order they are reported.
pub fn host_keys(table: &toml::Table, scenario: &toml::Table) -> Vec<String> {
    let mut keys = Vec::new();
    let every = |keys: &mut Vec<String>, section: &str| {
        for record in [scenario, table] {
            if let Some(t) = record.get(section).and_then(toml::Value::as_table) {
                for name in t.keys() {
                    let key = format!("{section}.{name}");
                    if !keys.contains(&key) {
                        keys.push(key);
                    }
                }
            }
        }
    };
    every(&mut keys, "galaxy");
    let named = |keys: &mut Vec<String>, section: &str, names: &[&str]| {
        keys.extend(names.iter().map(|n| format!("{section}.{n}")));
    };
    named(&mut keys, "bar", &["model", "pattern_speed_km_s_kpc"]);
    match value(scenario, "bar.model").and_then(toml::Value::as_str) {
        Some("ferrers") => named(
            &mut keys,
            "bar",
            &[
                "ferrers_mass_msun",
                "ferrers_semi_major_axis_kpc",
                "ferrers_axis_ratio_y",
                "ferrers_axis_ratio_z",
            ],
        ),
        _ => named(
            &mut keys,
            "bar",
            &[
                "strength",
                "scale_length_kpc",
                "normalisation",
                "vertical_taper_kpc",
            ],
        ),
    }
    every(&mut keys, "resonance");
    named(
        &mut keys,
        "subhaloes",
        &[
            "profile",
            "scale_radius_at_1e8_kpc",
            "scale_radius_factor",
            "velocity_dispersion_km_s",
            "star_speed_km_s",
        ],
    );
    named(&mut keys, "kick_response", &["speed_offset_km_s"]);
    keys
}

/// The host keys on which the table recorded as `table` and the scenario resolved as `scenario`
/// differ (none: the table holds for the scenario).
pub fn host_differences(table: &toml::Table, scenario: &toml::Table) -> Vec<HostDifference> {
    host_keys(table, scenario)
        .into_iter()
        .filter_map(|key| {
            let (t, s) = (value(table, &key), value(scenario, &key));
            (!same(t, s)).then(|| HostDifference {
                table: shown(t),
                scenario: shown(s),
                key,
            })
        })
        .collect()
}

/// `differences` in words, for messages.
fn listed(differences: &[HostDifference]) -> String {
    differences
        .iter()
        .map(|d| format!("{} = {} in the table, {} here", d.key, d.table, d.scenario))
        .collect::<Vec<_>>()
        .join("; ")
}

const MEASURE: &str = "measure one for this scenario with `erasure kick-response SCENARIO --out \
                       T.h5` (the same scenario and --set keys; kick-response sets response and \
                       response_table aside) and set subhaloes.response_table = \"T.h5\"";

/// A shipped table, read once per process: its table and source, and its recorded host.
struct Shipped {
    loaded: Arc<LoadedTable>,
    host: toml::Table,
}

fn shipped_tables() -> &'static [Result<Shipped, String>] {
    static TABLES: OnceLock<Vec<Result<Shipped, String>>> = OnceLock::new();
    TABLES.get_or_init(|| {
        SHIPPED
            .iter()
            .map(|s| {
                let record = record_from_json(s.json)?;
                let host = record_host(&record)?;
                Ok(Shipped {
                    loaded: Arc::new(loaded(record, "shipped", s.path.to_string())),
                    host,
                })
            })
            .collect()
    })
}

/// The shipped table at `path` (that of one of [`SHIPPED`], `data/kick_response_NAME.json`),
/// whatever host asks for it: for figures and tests that show one table.
pub fn shipped(path: &str) -> Result<Arc<LoadedTable>, String> {
    let at = SHIPPED
        .iter()
        .position(|s| s.path == path)
        .ok_or_else(|| format!("{path} is not a shipped table"))?;
    match &shipped_tables()[at] {
        Ok(table) => Ok(Arc::clone(&table.loaded)),
        Err(e) => Err(format!("{path}: {e}")),
    }
}

fn loaded(record: Record, kind: &'static str, path: String) -> LoadedTable {
    LoadedTable {
        table: record.table,
        source: TableSource {
            kind,
            path,
            git_commit: record.git_commit,
            seed: record.seed,
        },
    }
}

fn record_host(record: &Record) -> Result<toml::Table, String> {
    record
        .scenario_toml
        .parse::<toml::Table>()
        .map_err(|e| format!("its recorded scenario (provenance) is not TOML: {e}"))
}

/// The table `scenario` scales its kicks by: None with `response = "impulse"`, else the file of
/// `subhaloes.response_table` or the shipped table of the scenario's host (module docs); a
/// [`KeyError`] naming `subhaloes.response_table` or `subhaloes.response` says why there is none.
pub fn choose(scenario: &Scenario) -> Result<Option<Arc<LoadedTable>>, KeyError> {
    let path = scenario
        .resolved
        .subhaloes
        .as_ref()
        .and_then(|s| s.response_table.clone());
    let host = || {
        toml::Table::try_from(&scenario.resolved).map_err(|e| {
            KeyError::new(
                "subhaloes.response",
                "\"calibrated\"",
                format!("a scenario whose record serialises (it does not: {e})"),
            )
        })
    };
    match (scenario.subhaloes.response, path) {
        (ResponseModel::Impulse, None) => Ok(None),
        (ResponseModel::Impulse, Some(path)) => Err(KeyError::new(
            "subhaloes.response_table",
            format!("{path:?}"),
            "no table with subhaloes.response = \"impulse\" (a table scales the kicks only with \
             subhaloes.response = \"calibrated\"): remove the key, or set subhaloes.response = \
             \"calibrated\"",
        )),
        (ResponseModel::Calibrated, Some(path)) => from_file(&path, &host()?).map(Some),
        (ResponseModel::Calibrated, None) => shipped_for(&host()?).map(Some),
    }
}

fn shipped_for(host: &toml::Table) -> Result<Arc<LoadedTable>, KeyError> {
    let refuse = |allowed: String| KeyError::new("subhaloes.response", "\"calibrated\"", allowed);
    let mut closest: Option<(&str, Vec<HostDifference>)> = None;
    for (s, table) in SHIPPED.iter().zip(shipped_tables()) {
        let table = table.as_ref().map_err(|e| {
            refuse(format!(
                "\"impulse\" (the shipped table {} does not read: {e})",
                s.path
            ))
        })?;
        let differences = host_differences(&table.host, host);
        if differences.is_empty() {
            return Ok(Arc::clone(&table.loaded));
        }
        if closest
            .as_ref()
            .is_none_or(|(_, d)| differences.len() < d.len())
        {
            closest = Some((s.path, differences));
        }
    }
    let closest = closest.map_or(String::new(), |(path, differences)| {
        format!(
            " the closest, {path}, was measured with {}",
            listed(&differences)
        )
    });
    Err(refuse(format!(
        "\"impulse\", or \"calibrated\" with a kick-response table measured for this scenario's \
         host (halo, bar, resonance, subhalo profile and r_s(M), speed law, star's speed offset); \
         no shipped table is:{closest}; {MEASURE}"
    )))
}

fn from_file(path: &str, host: &toml::Table) -> Result<Arc<LoadedTable>, KeyError> {
    let refuse =
        |allowed: String| KeyError::new("subhaloes.response_table", format!("{path:?}"), allowed);
    let unreadable = |why: String| {
        refuse(format!(
            "the path of a table written by `erasure kick-response SCENARIO --out T.h5` (HDF5) or \
             by its --json (a file named *.json); {path}: {why}"
        ))
    };
    if path.is_empty() {
        return Err(unreadable("an empty path".into()));
    }
    let record = read_record(Path::new(path)).map_err(unreadable)?;
    let table_host = record_host(&record).map_err(unreadable)?;
    let differences = host_differences(&table_host, host);
    if !differences.is_empty() {
        return Err(refuse(format!(
            "a kick-response table measured for this scenario's host; {path} was measured with \
             {}; {MEASURE}",
            listed(&differences)
        )));
    }
    Ok(Arc::new(loaded(record, "file", path.to_string())))
}

/// The table and provenance of the file at `path`: `--json` output if it is named *.json,
/// else the HDF5 file of `--out`.
fn read_record(path: &Path) -> Result<Record, String> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        _ => format!("cannot read it: {e}"),
    })?;
    if meta.is_dir() {
        return Err("a directory, not a table file".into());
    }
    if !meta.is_file() {
        return Err("not a regular file (a FIFO, a device or a socket)".into());
    }
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if json {
        record_from_json(&read_json(path)?)
    } else {
        record_from_hdf5(path)
    }
}

fn read_json(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read it: {e}"))?;
    let mut bytes = Vec::new();
    file.take(MAX_TABLE_JSON_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read it: {e}"))?;
    if bytes.len() as u64 > MAX_TABLE_JSON_BYTES {
        return Err(format!(
            "longer than {MAX_TABLE_JSON_BYTES} bytes (256 MiB), the most a table file may hold"
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

fn record_from_json(text: &str) -> Result<Record, String> {
    #[derive(Deserialize)]
    struct Provenance {
        git_commit: String,
        seed: u64,
        scenario_toml: String,
    }
    #[derive(Deserialize)]
    struct Report {
        provenance: Provenance,
    }
    let p = serde_json::from_str::<Report>(text)
        .map_err(|e| {
            format!(
                "not the JSON of `erasure kick-response --json` (its `provenance` with \
                 git_commit, seed and scenario_toml): {e}"
            )
        })?
        .provenance;
    let table = ResponseTable::from_report_json(text).map_err(|e| e.to_string())?;
    Ok(Record {
        table,
        scenario_toml: p.scenario_toml,
        git_commit: p.git_commit,
        seed: p.seed,
    })
}

fn record_from_hdf5(path: &Path) -> Result<Record, String> {
    use std::io::Read;
    let mut head = [0u8; 8];
    let signed = std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head == b"\x89HDF\r\n\x1a\n";
    if !signed {
        return Err(
            "not an HDF5 file (it does not start with the HDF5 signature; a --json table must be \
             named *.json)"
                .into(),
        );
    }
    // One line of reason, not the HDF5 library's error stack (as `output::h5file` reads).
    hdf5::silence_errors(true);
    let file = hdf5::File::open(path).map_err(|e| {
        let text = e.to_string();
        format!(
            "HDF5 cannot open it (truncated or damaged?): {}",
            text.lines().next().unwrap_or("").trim()
        )
    })?;
    let not_ours = "(not a file of `erasure kick-response --out`?)";
    let text = |name: &str| {
        file.attr(name)
            .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>())
            .map(|v| v.as_str().to_string())
            .map_err(|_| format!("no text attribute `{name}` {not_ours}"))
    };
    let seed = file
        .attr("seed")
        .and_then(|a| a.read_scalar::<u64>())
        .map_err(|_| format!("no integer attribute `seed` {not_ours}"))?;
    let data = |name: &str, shape: Option<&[usize]>| -> Result<Vec<f64>, String> {
        let ds = file
            .dataset(name)
            .map_err(|_| format!("no dataset `{name}` {not_ours}"))?;
        let got = ds.shape();
        match shape {
            Some(want) if got != want => {
                return Err(format!(
                    "its dataset `{name}` has shape {got:?}, expected {want:?} (the axes' lengths)"
                ));
            }
            None if got.len() != 1 => {
                return Err(format!(
                    "its dataset `{name}` has shape {got:?}, expected one axis"
                ));
            }
            _ => {}
        }
        ds.read_raw::<f64>()
            .map_err(|e| format!("cannot read its dataset `{name}`: {e}"))
    };
    let masses = data("mass_msun", None)?;
    let impact_parameters = data("impact_parameter_kpc", None)?;
    let speeds = data("speed_km_s", None)?;
    let shape = [masses.len(), impact_parameters.len(), speeds.len()];
    // `/table` holds the values the fold reads (errors with the read-out's systematic), R'_GC
    // and the exponent below the slowest speed
    let optional = |name: &str| -> Result<Vec<f64>, String> {
        if file.link_exists(name) {
            data(name, Some(&shape))
        } else {
            Ok(Vec::new())
        }
    };
    let low_speed_exponent = file
        .dataset("table/low_speed_exponent")
        .and_then(|d| d.read_scalar::<f64>())
        .map_err(|_| format!("no scalar dataset `table/low_speed_exponent` {not_ours}"))?;
    let table = ResponseTable {
        response_inertial: data("table/response_inertial", Some(&shape))?,
        response_inertial_error: data("table/response_inertial_error", Some(&shape))?,
        response_galactic_centre: data("table/response_galactic_centre", Some(&shape))?,
        response_galactic_centre_error: data("table/response_galactic_centre_error", Some(&shape))?,
        response_galactic_centre_per_fixed_impulse: optional(
            "table/response_galactic_centre_per_fixed_impulse",
        )?,
        response_galactic_centre_per_fixed_impulse_error: optional(
            "table/response_galactic_centre_per_fixed_impulse_error",
        )?,
        low_speed_exponent,
        masses_msun: masses,
        impact_parameters_kpc: impact_parameters,
        speeds_km_s: speeds,
    };
    table.check().map_err(|e| e.to_string())?;
    Ok(Record {
        table,
        scenario_toml: text("scenario")?,
        git_commit: text("git_commit")?,
        seed,
    })
}

/// `raw`'s `subhaloes.response_table` made absolute: joined to `base` (the scenario file's
/// directory; None: the working directory) when relative (module docs, "Paths"). An empty
/// path is left for [`choose`] to refuse.
pub(super) fn anchor(raw: &mut RawScenario, base: Option<&Path>) -> Result<(), KeyError> {
    let Some(path) = raw
        .subhaloes
        .as_mut()
        .and_then(|s| s.response_table.as_mut())
        .filter(|p| !p.is_empty())
    else {
        return Ok(());
    };
    let joined: PathBuf = match base {
        Some(base) => base.join(path.as_str()),
        None => PathBuf::from(path.as_str()),
    };
    let absolute = std::path::absolute(&joined).map_err(|e| {
        KeyError::new(
            "subhaloes.response_table",
            format!("{path:?}"),
            format!("a path that can be made absolute (this one cannot: {e})"),
        )
    })?;
    let Some(text) = absolute.to_str().map(str::to_string) else {
        return Err(KeyError::new(
            "subhaloes.response_table",
            format!("{path:?}"),
            format!(
                "a path that is UTF-8 once joined to the scenario's directory ({} is not)",
                absolute.display()
            ),
        ));
    };
    *path = text;
    Ok(())
}
