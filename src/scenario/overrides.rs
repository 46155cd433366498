//! Overrides: [`Scenario::with_override`] edits one key of the scenario as given and validates
//! the result exactly as a file is validated (the same code, so the same error messages, naming
//! the key). The command line's `--set KEY=VALUE` (repeatable) is [`parse_assignment`] then
//! [`Scenario::with_overrides`]; every output's resolved scenario then includes the overrides.
//!
//! Syntax: `KEY` is `seed` or `section.key` (`subhaloes.wdm_mass_kev`, `ensemble.stars`,
//! `flyby.geometry`), the names of the scenario file; `VALUE` is a TOML value (`3`, `1e8`,
//! `"ferrers"`, `[0.0, 0.025]`, `true`). A value that is not valid TOML is taken as a string, so
//! `--set bar.model=ferrers` works without shell-quoted double quotes.

use super::error::echoed;
use super::{Scenario, ScenarioError, parse};

/// One override: a dotted key and its new value.
pub type Override = (String, toml::Value);

/// `KEY=VALUE` as an [`Override`] (split at the first `=`); an error says what is expected.
pub fn parse_assignment(text: &str) -> Result<Override, String> {
    let (key, value) = text.split_once('=').ok_or_else(|| {
        format!("`{text}`: expected KEY=VALUE, e.g. subhaloes.wdm_mass_kev=3 or ensemble.stars=100")
    })?;
    let key = key.trim();
    if key.is_empty() {
        return Err(format!("`{text}`: the key before `=` is empty"));
    }
    let value = value.trim();
    // An integer TOML cannot hold would otherwise become the string "18446744073709551615".
    let digits = value.strip_prefix(['-', '+']).unwrap_or(value);
    if !digits.is_empty()
        && digits.bytes().all(|c| c.is_ascii_digit())
        && value.parse::<i64>().is_err()
    {
        return Err(format!(
            "`{text}`: {} is out of range: integers are 64-bit, at most {} in magnitude",
            super::error::shortened(value),
            i64::MAX
        ));
    }
    let parsed = format!("value = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("value"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    Ok((key.to_string(), parsed))
}

impl Scenario {
    /// This scenario with `key` (`seed` or `section.key`) set to `value`, re-validated as a file
    /// would be: an unknown key, a wrong type or a bad value gives the file's error naming the
    /// key. Defaults that follow other keys are re-derived.
    pub fn with_override(&self, key: &str, value: toml::Value) -> Result<Scenario, ScenarioError> {
        self.with_overrides(&[(key.to_string(), value)])
    }

    /// This scenario with every override applied in order (a later one wins), then validated
    /// once.
    pub fn with_overrides(&self, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
        if overrides.is_empty() {
            return Ok(self.clone());
        }
        let shown: Vec<String> = overrides
            .iter()
            .map(|(k, v)| format!("{k} = {}", echoed(&v.to_string())))
            .collect();
        let label = format!("{} with {}", self.source, shown.join(", "));
        let bad = |message: String| ScenarioError::Parse {
            file: label.clone(),
            message,
        };
        let mut table = toml::Table::try_from(&self.given)
            .map_err(|e| bad(format!("the scenario as given does not serialise: {e}")))?;
        for (key, value) in overrides {
            let (section, name) = match key.split_once('.') {
                None => (None, key.as_str()),
                Some((section, name)) => (Some(section), name),
            };
            if name.is_empty() || name.contains('.') || section.is_some_and(str::is_empty) {
                return Err(bad(format!(
                    "key `{key}`: expected `seed` or `section.key` (e.g. `subhaloes.wdm_mass_kev`)"
                )));
            }
            let target = match section {
                None => &mut table,
                Some(section) => table
                    .entry(section)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .ok_or_else(|| bad(format!("key `{key}`: `{section}` is not a section")))?,
            };
            target.insert(name.to_string(), value.clone());
        }
        // The same path as a file: TOML text, then serde (unknown keys, types), then resolve.
        let text = toml::to_string(&table).map_err(|e| bad(e.to_string()))?;
        let mut scenario = parse(&text, &label).map_err(|e| match e {
            // Line numbers would point into the merged text, which the user never saw.
            ScenarioError::Parse { file, message } => ScenarioError::Parse {
                file,
                message: without_line_number(&message),
            },
            other => other,
        })?;
        scenario.source = self.source.clone();
        Ok(scenario)
    }
}

/// `... (line 34: `x = 3`): ...` without the `line 34: ` part.
fn without_line_number(message: &str) -> String {
    let Some(start) = message.find("(line ") else {
        return message.to_string();
    };
    let rest = &message[start + "(line ".len()..];
    let digits = rest.chars().take_while(char::is_ascii_digit).count();
    match rest[digits..].strip_prefix(": ") {
        Some(tail) if digits > 0 => format!("{}({tail}", &message[..start]),
        _ => message.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_as_toml_or_else_as_a_bare_string() {
        let (k, v) = parse_assignment("subhaloes.wdm_mass_kev=3").unwrap();
        assert_eq!(
            (k.as_str(), v),
            ("subhaloes.wdm_mass_kev", toml::Value::Integer(3))
        );
        let (_, v) = parse_assignment("subhaloes.mass_min_msun = 1e8").unwrap();
        assert_eq!(v, toml::Value::Float(1e8));
        let (_, v) = parse_assignment("bar.model=\"ferrers\"").unwrap();
        assert_eq!(v, toml::Value::String("ferrers".into()));
        let (_, v) = parse_assignment("bar.model=ferrers").unwrap();
        assert_eq!(v, toml::Value::String("ferrers".into()));
        let (_, v) = parse_assignment("flyby.delays_gyr=[0.0, 0.025]").unwrap();
        assert_eq!(v.as_array().map(Vec::len), Some(2));
        assert!(parse_assignment("no_equals_sign").is_err());
        let too_big = parse_assignment("ensemble.steps_per_libration=18446744073709551615");
        assert!(too_big.unwrap_err().contains("out of range"));
        let (_, v) = parse_assignment("seed=9223372036854775807").unwrap();
        assert_eq!(v, toml::Value::Integer(i64::MAX));
        assert!(parse_assignment("=3").is_err());
    }

    #[test]
    fn the_overrides_named_in_a_message_are_echoed_short() {
        let base = parse(super::super::file::FIDUCIAL_TOML, "fiducial").unwrap();
        let message = base
            .with_override("subhaloes.mass_max_msun", toml::Value::Float(1e300))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("subhaloes.mass_max_msun = 1e300"),
            "{message}"
        );
        assert!(!message.contains("000000000000000000000"), "{message}");
    }

    #[test]
    fn line_numbers_of_the_merged_text_are_dropped() {
        assert_eq!(
            without_line_number("key `a.b` (line 34: `b = 3`): unknown field `b`"),
            "key `a.b` (`b = 3`): unknown field `b`"
        );
        assert_eq!(without_line_number("no line here"), "no line here");
    }
}
