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
    pub fn new(
        key: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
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
