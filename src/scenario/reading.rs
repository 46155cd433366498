//! Reading scenario files: the size bound, the files this process read (so writers never
//! replace them), loading a path or the embedded fiducial, and turning toml's errors into
//! messages that name the key and show the line.

use super::Scenario;
use super::error::ScenarioError;
use super::file::{FIDUCIAL_SOURCE, FIDUCIAL_TOML, parse_in};
use std::path::Path;

/// The largest scenario file read, bytes. The fiducial file is 4 kB; a scenario is a few dozen
/// keys, so 4 MiB leaves room for long comments and lists (`delays_gyr`) while `erasure analytic
/// /dev/zero` fails after reading 4 MiB instead of filling the memory.
pub const MAX_SCENARIO_BYTES: u64 = 4 * 1024 * 1024;

/// A scenario file this process has read: where, and its identity (device, inode), so that
/// writers can refuse to replace it (`output::h5file`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoadedFile {
    pub path: std::path::PathBuf,
    pub device: u64,
    pub inode: u64,
}

fn loaded() -> &'static std::sync::Mutex<Vec<LoadedFile>> {
    static LOADED: std::sync::OnceLock<std::sync::Mutex<Vec<LoadedFile>>> =
        std::sync::OnceLock::new();
    LOADED.get_or_init(|| std::sync::Mutex::new(Vec::new()))
}

/// Every scenario file [`load`] has read in this process (a process-wide record, so that each
/// writer can refuse to overwrite an input whatever command loaded it).
pub fn loaded_files() -> Vec<LoadedFile> {
    loaded().lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Read at most [`MAX_SCENARIO_BYTES`] of `path` as UTF-8, recording its identity.
fn read_scenario_file(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    use std::os::unix::fs::MetadataExt;
    let file = path.display().to_string();
    let io = |source| ScenarioError::Io {
        file: file.clone(),
        source,
    };
    let handle = std::fs::File::open(path).map_err(io)?;
    let meta = handle.metadata().map_err(io)?;
    if meta.is_dir() {
        return Err(io(std::io::Error::other(
            "it is a directory, not a TOML file",
        )));
    }
    let mut bytes = Vec::new();
    handle
        .take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(io(std::io::Error::other(format!(
            "longer than {MAX_SCENARIO_BYTES} bytes (4 MiB), the most a scenario file may hold; is it a scenario file?"
        ))));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        ))
    })?;
    loaded()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(LoadedFile {
            path: path.to_path_buf(),
            device: meta.dev(),
            inode: meta.ino(),
        });
    Ok(text)
}

/// Load the scenario at `path`, or the embedded fiducial one when `path` is None. A relative
/// path in the file (`subhaloes.response_table`) is taken from the file's directory.
pub fn load(path: Option<&Path>) -> Result<Scenario, ScenarioError> {
    load_as(path, false)
}

/// [`load`] for `erasure kick-response`, which measures a response table and scales no kick by
/// one: the file's `[subhaloes] response` and `response_table` are set aside (the scenario
/// resolves with the impulse, and its record, the measured table's host, holds neither), so that
/// a table can be measured for a calibrated scenario whose host has none yet, or whose
/// `response_table` names the file about to be written. Neither is a host key
/// (`response_table`), so the table serves the calibrated scenario.
pub fn load_measuring(path: Option<&Path>) -> Result<Scenario, ScenarioError> {
    load_as(path, true)
}

fn load_as(path: Option<&Path>, measuring: bool) -> Result<Scenario, ScenarioError> {
    match path {
        None => parse_in(FIDUCIAL_TOML, FIDUCIAL_SOURCE, None, measuring),
        Some(path) => {
            let text = read_scenario_file(path)?;
            parse_in(&text, &path.display().to_string(), path.parent(), measuring)
        }
    }
}

/// toml's own message (which names the offending key for unknown keys and the expected type for
/// wrong ones) prefixed with the dotted key, the line as written (so the value is shown) and its
/// line number. The key is read back from the text at the error's span: the section header
/// above it and the key left of `=` on its line.
pub(super) fn describe_toml_error(error: &toml::de::Error, text: &str) -> String {
    let message = error
        .message()
        .trim()
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
        .replace("expected u64", "expected an integer >= 0");
    // toml quotes the bad value in full: cut every long word (a 50 MB string is one word).
    let message = message
        .split(' ')
        .map(super::error::shortened)
        .collect::<Vec<_>>()
        .join(" ");
    let Some(span) = error.span() else {
        return message;
    };
    let start = span.start.min(text.len());
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let message = with_dates_named(message, &text[line_start..line_end]);
    let line = super::error::shortened(text[line_start..line_end].trim());
    let line = line.as_str();
    let line_number = text[..line_start].matches('\n').count() + 1;
    let section = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .and_then(|l| l.strip_prefix('['))
        .and_then(|l| l.split(']').next())
        .map(str::trim);
    match line.split_once('=') {
        Some((key, _)) if !line.starts_with('[') => {
            let key = key.trim();
            let dotted = match section {
                Some(section) => format!("{section}.{key}"),
                None => key.to_string(),
            };
            // serde knows only "u64"; say the key's real minimum.
            let message = match integer_minimum(&dotted) {
                Some(min) if min > 0 => {
                    message.replace("an integer >= 0", &format!("an integer >= {min}"))
                }
                _ => message,
            };
            format!("key `{dotted}` (line {line_number}: `{line}`): {message}")
        }
        _ if line.starts_with("[[") => {
            let name = line.trim_matches(|c| c == '[' || c == ']').trim();
            format!(
                "line {line_number} (`{line}`): `[[{name}]]` makes `{name}` an array of tables; `{name}` must be a table: write `[{name}]`"
            )
        }
        _ => format!("line {line_number} (`{line}`): {message}"),
    }
}

/// toml hands a date or time to serde as a map (its internal form), so a date where a number
/// belongs reads "invalid type: map": say instead that `raw_line`'s value is a date (or time,
/// or date-time), as written.
fn with_dates_named(message: String, raw_line: &str) -> String {
    const MAP: &str = "invalid type: map, ";
    let Some((_, value)) = raw_line.split_once('=').filter(|_| message.contains(MAP)) else {
        return message;
    };
    let found = std::iter::once(value)
        .chain(value.split([',', '[', ']', '{', '}', '#']))
        .find_map(|v| v.trim().parse::<toml::value::Datetime>().ok());
    match found {
        None => message,
        Some(datetime) => {
            let kind = match (datetime.date, datetime.time) {
                (Some(_), Some(_)) => "a date-time",
                (Some(_), None) => "a date",
                _ => "a time",
            };
            let shown = super::error::shortened(&datetime.to_string());
            message.replacen(MAP, &format!("found {kind} `{shown}`; "), 1)
        }
    }
}

/// The smallest value the integer (u64) key `dotted` accepts, for messages.
fn integer_minimum(dotted: &str) -> Option<u64> {
    match dotted {
        "seed" => Some(0),
        "ensemble.steps_per_libration" => Some(8),
        "ensemble.stars"
        | "flyby.slow_angles"
        | "flyby.grid_masses"
        | "flyby.grid_impact_parameters"
        | "flyby.grid_speeds"
        | "flyby.grid_slow_angles"
        | "flyby.map_masses"
        | "flyby.map_scale_radii" => Some(1),
        _ => None,
    }
}
