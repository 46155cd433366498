//! Overrides: [`Scenario::with_override`] edits one key of the scenario as given and validates
//! the result exactly as a file is validated (the same code, so the same error messages, naming
//! the key). The command line's `--set KEY=VALUE` (repeatable) is [`parse_assignment`] then
//! [`Scenario::with_overrides`]; every output's resolved scenario then includes the overrides.
//!
//! Syntax: `KEY` is `seed` or `section.key` (`subhaloes.wdm_mass_kev`, `ensemble.stars`,
//! `flyby.geometry`), the names of the scenario file; `VALUE` is a TOML value (`3`, `1e8`,
//! `"ferrers"`, `[0.0, 0.025]`, `true`). A value that is not valid TOML is taken as a string, so
//! `--set bar.model=ferrers` works without shell-quoted double quotes.

use super::error::{echoed, is_hidden, shortened};
use super::{RawScenario, Scenario, ScenarioError, parse};

/// One override: a dotted key and its new value.
pub type Override = (String, toml::Value);

/// `KEY=VALUE` as an [`Override`] (split at the first `=`); an error says what is expected.
/// A KEY or VALUE holding a newline or another control or invisible character is refused:
/// TOML would read the text after a newline as more keys (`bar.strength=0.03\n[galaxy]...`),
/// so an override could set, or silently drop, keys its KEY does not name.
pub fn parse_assignment(text: &str) -> Result<Override, String> {
    let (key, value) = text.split_once('=').ok_or_else(|| {
        format!(
            "`{}`: expected KEY=VALUE, e.g. subhaloes.wdm_mass_kev=3 or ensemble.stars=100",
            shortened(text)
        )
    })?;
    refuse_hidden(
        text,
        "KEY",
        key,
        "`seed` or `section.key`, as named in a scenario file",
    )?;
    refuse_hidden(
        text,
        "VALUE",
        value,
        "one TOML value on one line (`3`, `1e8`, `\"ferrers\"`, `[0.0, 0.025]`, `true`)",
    )?;
    let key = key.trim();
    if key.is_empty() {
        return Err(format!(
            "`{}`: the key before `=` is empty",
            shortened(text)
        ));
    }
    let value = value.trim();
    // An integer TOML cannot hold would otherwise become the string "18446744073709551615".
    let digits = value.strip_prefix(['-', '+']).unwrap_or(value);
    if !digits.is_empty()
        && digits.bytes().all(|c| c.is_ascii_digit())
        && value.parse::<i64>().is_err()
    {
        return Err(format!(
            "`{}`: {} is out of range: integers are 64-bit, at most {} in magnitude",
            shortened(text),
            shortened(value),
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

/// An error naming the first control or invisible character of `part` (the KEY or VALUE of
/// `text`), if it has one, and what `part` may be.
fn refuse_hidden(text: &str, which: &str, part: &str, allowed: &str) -> Result<(), String> {
    match part.chars().enumerate().find(|(_, c)| is_hidden(*c)) {
        None => Ok(()),
        Some((at, c)) => Err(format!(
            "`{}`: the {which} holds `{}` (character {} of the {which}), a control or \
             invisible character: allowed: {allowed}, with no control or invisible character",
            shortened(text),
            shortened(&c.to_string()),
            at + 1
        )),
    }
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
            .map(|(k, v)| format!("{} = {}", shortened(k), echoed(&v.to_string())))
            .collect();
        let label = format!("{} with {}", self.source, shown.join(", "));
        let bad = |message: String| ScenarioError::Parse {
            file: label.clone(),
            message,
        };
        let mut table = toml::Table::try_from(&self.given)
            .map_err(|e| bad(format!("the scenario as given does not serialise: {e}")))?;
        let layout = Layout::of_scenarios();
        for (key, value) in overrides {
            let (section, name) = layout.target(key, value).map_err(bad)?;
            let target = match section {
                None => &mut table,
                Some(section) => table
                    .entry(section)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                    .as_table_mut()
                    .ok_or_else(|| {
                        bad(format!(
                            "key `{}`: `{}` is not a section",
                            shortened(key),
                            shortened(section)
                        ))
                    })?,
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

/// The top level of a scenario file: its keys (`seed`) and its sections (`[bar]`, ...), read
/// from [`RawScenario`] itself so that a new section needs no second list here.
struct Layout {
    keys: Vec<&'static str>,
    sections: Vec<&'static str>,
}

impl Layout {
    fn of_scenarios() -> Layout {
        // A top-level field whose default is not a table is a key; the rest (including
        // `rare_events`, which has no default) are sections.
        let defaults =
            toml::Table::try_from(RawScenario::default().with_defaults()).unwrap_or_default();
        let (keys, sections) = field_names::<RawScenario>()
            .iter()
            .partition(|f| defaults.get(**f).is_some_and(|v| !v.is_table()));
        Layout { keys, sections }
    }

    fn listed(names: &[&str]) -> String {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Where override `key` = `value` goes: (section, key in it), or why it cannot be set. A
    /// KEY naming a whole section is refused, whatever its value: a table there would replace
    /// every key of the section the file gives, not only the ones it names.
    fn target<'k>(
        &self,
        key: &'k str,
        value: &toml::Value,
    ) -> Result<(Option<&'k str>, &'k str), String> {
        let sections = Self::listed(&self.sections);
        let keys = Self::listed(&self.keys);
        let given = shortened(key);
        match key.split_once('.') {
            None if self.keys.contains(&key) => Ok((None, key)),
            None if self.sections.contains(&key) => Err(format!(
                "key `{given}` = {}: `{given}` is the section `[{given}]`, not one key; a value \
                 for it would replace the whole section, dropping the keys the file gives: \
                 allowed: {keys} or `section.key`; set the section's keys one at a time, as \
                 `{given}.KEY=VALUE`",
                echoed(&value.to_string())
            )),
            None => Err(format!(
                "key `{given}`: no such key: allowed: {keys} or `section.key` with the section \
                 one of {sections}"
            )),
            Some((section, name)) => {
                if name.is_empty() || name.contains('.') || section.is_empty() {
                    Err(format!(
                        "key `{given}`: expected `seed` or `section.key` (e.g. \
                         `subhaloes.wdm_mass_kev`)"
                    ))
                } else if self.keys.contains(&section) {
                    Err(format!(
                        "key `{given}`: `{section}` is a key, not a section: write \
                         `{section}=VALUE`"
                    ))
                } else if !self.sections.contains(&section) {
                    Err(format!(
                        "key `{given}`: there is no section `{}`: allowed: a section among \
                         {sections}, or the key {keys}",
                        shortened(section)
                    ))
                } else {
                    Ok((Some(section), name))
                }
            }
        }
    }
}

/// The field names serde's derive passes to the deserializer of `T` (with
/// `deny_unknown_fields`, the only ones it accepts), read by handing it a deserializer that
/// records them and stops.
fn field_names<T: serde::de::DeserializeOwned>() -> &'static [&'static str] {
    struct Recorder<'a>(&'a mut &'static [&'static str]);
    impl<'de> serde::Deserializer<'de> for Recorder<'_> {
        type Error = serde::de::value::Error;
        fn deserialize_any<V: serde::de::Visitor<'de>>(
            self,
            _: V,
        ) -> Result<V::Value, Self::Error> {
            Err(serde::de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: serde::de::Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(serde::de::Error::custom("field names recorded"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    let _ = T::deserialize(Recorder(&mut fields));
    fields
}

/// `... (line 34: `x = 3`): ...` without the `line 34: ` part, and `line 18 (`[x]`): ...`
/// (a line that holds no key) without the `line 18 ` part.
fn without_line_number(message: &str) -> String {
    let digits = |text: &str| text.chars().take_while(char::is_ascii_digit).count();
    if let Some(rest) = message.strip_prefix("line ") {
        let n = digits(rest);
        if n > 0 && rest[n..].starts_with(" (") {
            return rest[n + 1..].to_string();
        }
    }
    let Some(start) = message.find("(line ") else {
        return message.to_string();
    };
    let rest = &message[start + "(line ".len()..];
    let n = digits(rest);
    match rest[n..].strip_prefix(": ") {
        Some(tail) if n > 0 => format!("{}({tail}", &message[..start]),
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
        assert_eq!(
            without_line_number("line 18 (`[x]`): unknown field `x`"),
            "(`[x]`): unknown field `x`"
        );
        assert_eq!(without_line_number("no line here"), "no line here");
    }
}
