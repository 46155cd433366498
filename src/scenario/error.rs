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
    /// `value` is echoed as [`shortened`]: a number in exponent form where that is shorter
    /// (`1e300`, not 301 digits), anything else cut at 80 characters.
    pub fn new(
        key: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            key: key.into(),
            value: echoed(&value.to_string()),
            allowed: allowed.into(),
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
        let exponent = format!("{x:e}");
        if exponent.len() < value.len() {
            return shortened(&exponent);
        }
    }
    shortened(value)
}

/// Echo at most this many characters of a value in a message.
pub const ECHO_CHARS: usize = 80;

/// `text` as echoed in messages: whole if at most [`ECHO_CHARS`] characters, else its first
/// [`ECHO_CHARS`] characters and "…(N bytes)", N the whole length (a 50 MB value is not
/// echoed in full).
pub fn shortened(text: &str) -> String {
    match text.char_indices().nth(ECHO_CHARS) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}…({} bytes)", &text[..cut], text.len()),
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{file}: cannot read the scenario: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key or a wrong type (toml's message names the key and line).
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: key `{}` = {}: allowed: {}", .error.key, .error.value, .error.allowed)]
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
