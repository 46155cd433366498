//! Scenario errors: every one names the file, the key, the value and what is allowed.

use std::fmt;

/// A bad value for one key, before the file name is known (validators return this).
#[derive(Clone, Debug, PartialEq)]
pub struct KeyError {
    /// Dotted key, e.g. `subhaloes.mass_min_msun`.
    pub key: String,
    /// The offending value as written (TOML syntax).
    pub value: String,
    /// What is allowed, e.g. "a finite number > 0".
    pub allowed: String,
}

impl KeyError {
    /// `value` is echoed as [`echoed`]: a number in exponent form where that is shorter
    /// (`1e300`, not 301 digits), anything else escaped and cut at 80 characters; the numbers
    /// quoted in `allowed` are shortened the same way ([`with_short_numbers`]).
    pub fn new(
        key: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            key: key.into(),
            value: echoed(&value.to_string()),
            allowed: with_short_numbers(&allowed.into()),
        }
    }
}

/// A value as echoed in messages: a float the shorter way (`1e-9` rather than `0.000000001`,
/// `1e300` rather than 301 digits; integers of up to 20 digits, as u64 and i64 are, stay as
/// written), then [`shortened`].
pub fn echoed(value: &str) -> String {
    if (value.contains(['.', 'e']) || value.len() > 20)
        && let Ok(x) = value.parse::<f64>()
    {
        // `{:e}` prints the shortest digits that read back as the same f64.
        let exponent = format!("{x:e}");
        if exponent.len() < value.len() {
            return shortened(&exponent);
        }
    }
    shortened(value)
}

/// `text` with every number in it (a word, less surrounding punctuation, that reads as an
/// f64) echoed as [`echoed`] does, and escaped: for the "allowed" part of a message, which may
/// quote another key's value (`a value >= flyby.grid_mass_min_msun = 1e300`) but is otherwise
/// the program's own words, so it is not cut.
pub fn with_short_numbers(text: &str) -> String {
    text.split(' ')
        .map(|word| {
            let core = word.trim_matches(|c: char| "()[],;:`".contains(c));
            if core.len() > 20 && core.parse::<f64>().is_ok() {
                word.replacen(core, &echoed(core), 1)
            } else {
                escaped(word)
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Echo at most this many characters of a value in a message.
pub const ECHO_CHARS: usize = 80;

/// `text` as echoed in messages: [`escaped`], then whole if at most [`ECHO_CHARS`] characters,
/// else its first [`ECHO_CHARS`] characters and "…(N bytes)", N the length of `text` as given
/// (a 50 MB value is not echoed in full).
pub fn shortened(text: &str) -> String {
    let mut out = String::new();
    for (shown, c) in text.chars().enumerate() {
        if shown == ECHO_CHARS {
            return format!("{out}…({} bytes)", text.len());
        }
        out.push_str(&escaped_char(c));
    }
    out
}

/// `text` with every character that would not show as itself on a terminal written as an
/// escape: `\0`, `\n`, `\r`, `\t`, and `\u{202e}` for the other control characters and
/// for the invisible format characters (bidirectional overrides and isolates, zero-width
/// spaces and joiners, line and paragraph separators, the byte-order mark), which could
/// otherwise reorder or hide the rest of the message.
pub fn escaped(text: &str) -> String {
    text.chars().map(escaped_char).collect()
}

fn escaped_char(c: char) -> String {
    match c {
        '\0' => "\\0".to_string(),
        '\n' => "\\n".to_string(),
        '\r' => "\\r".to_string(),
        '\t' => "\\t".to_string(),
        c if is_hidden(c) => format!("\\u{{{:x}}}", c as u32),
        c => c.to_string(),
    }
}

/// A control character (Unicode Cc) or an invisible format character (see [`escaped`]).
pub fn is_hidden(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061c}'
                | '\u{180e}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2060}'..='\u{2069}'
                | '\u{feff}'
                | '\u{fff9}'..='\u{fffb}'
        )
}

/// Why a scenario could not be loaded. The file label is shown [`escaped`] (a path, or a
/// path and the overrides, may hold any character).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{}: cannot read the scenario: {source}", escaped(.file))]
    Io {
        file: String,
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key or a wrong type (toml's message names the key and line).
    #[error("{}: {message}", escaped(.file))]
    Parse { file: String, message: String },
    #[error("{}: key `{}` = {}: allowed: {}", escaped(.file), .error.key, .error.value, .error.allowed)]
    Invalid { file: String, error: KeyError },
}

/// `value` must be finite and > 0.
pub fn positive(key: &str, value: f64) -> Result<f64, KeyError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(KeyError::new(key, value, "a finite number > 0"))
    }
}

/// `value` must be finite and >= 0.
pub fn non_negative(key: &str, value: f64) -> Result<f64, KeyError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(KeyError::new(key, value, "a finite number >= 0"))
    }
}

/// `value` must be finite.
pub fn finite(key: &str, value: f64) -> Result<f64, KeyError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(KeyError::new(key, value, "a finite number"))
    }
}
