//! How a report shows a statistic that is not available for its sample
//! (`montecarlo::statistics::Stat`), in every JSON object the program writes:
//! the key keeps its place and holds `null` (one element of an array: `null` there), and a
//! sibling key `<key>_na_reason` holds the reason ("1 star", "0 escapes", "< 4 stars"; in an
//! array, the reason per element, `null` where the value is available). The sibling appears only
//! when some value is not available, so output at ordinary sample sizes has exactly the keys it
//! always had.

use crate::montecarlo::statistics::Stat;
use serde::Serialize;
use serde::ser::SerializeMap;
use serde_json::{Map, Value};

/// The name of the reason key beside `key`.
pub fn reason_key(key: &str) -> String {
    format!("{key}_na_reason")
}

/// Each value, or None where not available (serialised as null).
pub fn available<T: Copy>(v: &[Stat<T>]) -> Vec<Option<T>> {
    v.iter().map(|s| s.ok()).collect()
}

/// The reason per element (None where available), or None if every value is available.
pub fn reasons<T>(v: &[Stat<T>]) -> Option<Vec<Option<String>>> {
    v.iter().any(Result::is_err).then(|| {
        v.iter()
            .map(|s| s.as_ref().err().map(ToString::to_string))
            .collect()
    })
}

/// `key: [values or null]` and, if any is not available, `key_na_reason: [...]`, into a serde map.
pub fn serialize_series<M: SerializeMap, T: Serialize + Copy>(
    map: &mut M,
    key: &str,
    v: &[Stat<T>],
) -> Result<(), M::Error> {
    map.serialize_entry(key, &available(v))?;
    if let Some(r) = reasons(v) {
        map.serialize_entry(&reason_key(key), &r)?;
    }
    Ok(())
}

/// `key: value or null` and, if not available, `key_na_reason: "..."`, into a JSON object.
pub fn insert(object: &mut Map<String, Value>, key: &str, s: Stat<Value>) {
    match s {
        Ok(v) => {
            object.insert(key.into(), v);
        }
        Err(reason) => {
            object.insert(key.into(), Value::Null);
            object.insert(reason_key(key), reason.to_string().into());
        }
    }
}

/// `key: [value or null]` and, if any is not available, `key_na_reason: [...]`, into a JSON
/// object.
pub fn insert_series(object: &mut Map<String, Value>, key: &str, v: &[Stat<Value>]) {
    let values = v.iter().map(|s| s.clone().unwrap_or(Value::Null)).collect();
    object.insert(key.into(), Value::Array(values));
    if let Some(r) = reasons(v) {
        object.insert(reason_key(key), serde_json::json!(r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::statistics::{Counted, NotAvailable};

    #[test]
    fn reason_key_appears_only_beside_a_value_that_is_not_available() {
        let one_star = NotAvailable::too_few(1, 2, Counted::Stars);
        let mut o = Map::new();
        insert(&mut o, "a", Ok(1.5.into()));
        insert(&mut o, "b", Err(one_star));
        insert_series(&mut o, "c", &[Ok(2.into()), Ok(3.into())]);
        insert_series(&mut o, "d", &[Ok(2.into()), Err(one_star)]);
        let keys: Vec<&str> = o.keys().map(String::as_str).collect();
        assert_eq!(keys, ["a", "b", "b_na_reason", "c", "d", "d_na_reason"]);
        assert_eq!(o["b"], Value::Null);
        assert_eq!(o["b_na_reason"], "1 star");
        assert_eq!(o["d_na_reason"], serde_json::json!([null, "1 star"]));
    }
}
