//! Every non-finite float in a `Serialize` value, by path: a `serde::Serializer` that walks the
//! value and records where it meets NaN or an infinity. Checking the JSON instead would miss
//! them: serde_json writes NaN and infinities as `null`, the same as an absent `Option`.
//!
//! Paths read like field access: `bars[2].resonance.epsilon_km2_s2`, `cells["fixed"][0].r`.

use serde::ser::{self, Serialize};
use std::fmt;

/// The paths of every NaN or infinite `f32`/`f64` in `value` (empty: all finite).
pub fn non_finite_paths<T: Serialize + ?Sized>(value: &T) -> Vec<String> {
    let mut walker = Walker::default();
    // The walker itself never fails; a report's own `Serialize` may (a map key that is not a
    // string, say): then that is recorded as a finding too.
    if let Err(e) = value.serialize(&mut walker) {
        walker.bad.push(format!("<serialize error: {e}>"));
    }
    walker.bad
}

#[derive(Default)]
struct Walker {
    path: Vec<String>,
    bad: Vec<String>,
}

impl Walker {
    fn here(&self) -> String {
        let mut s = String::new();
        for part in &self.path {
            if !part.starts_with('[') && !s.is_empty() {
                s.push('.');
            }
            s.push_str(part);
        }
        if s.is_empty() { "<root>".into() } else { s }
    }

    fn float(&mut self, x: f64) {
        if !x.is_finite() {
            let here = self.here();
            self.bad.push(format!("{here} = {x}"));
        }
    }

    fn nested<T: Serialize + ?Sized>(&mut self, label: String, value: &T) -> Result<(), Never> {
        self.path.push(label);
        let r = value.serialize(&mut *self);
        self.path.pop();
        r
    }
}

/// The walker's error type (it raises none itself; serde's contract needs one).
#[derive(Debug)]
pub struct Never(String);

impl fmt::Display for Never {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Never {}

impl ser::Error for Never {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Never(msg.to_string())
    }
}

/// A sequence, tuple or map being walked, with the index of the next element.
struct Compound<'a> {
    walker: &'a mut Walker,
    index: usize,
    key: Option<String>,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        let label = format!("[{}]", self.index);
        self.index += 1;
        self.walker.nested(label, value)
    }
}

macro_rules! ignore {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _: $t) -> Result<(), Never> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = Never;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_u8: u8, serialize_u16: u16, serialize_u32: u32,
        serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> Result<(), Never> {
        self.float(v as f64);
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> Result<(), Never> {
        self.float(v);
        Ok(())
    }
    fn serialize_none(self) -> Result<(), Never> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), Never> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Never> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Never> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Never> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Never> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), Never> {
        self.nested(variant.to_string(), value)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Never> {
        Ok(Compound {
            walker: self,
            index: 0,
            key: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Compound<'a>, Never> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<Compound<'a>, Never> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, Never> {
        self.path.push(variant.to_string());
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Compound<'a>, Never> {
        self.serialize_seq(len)
    }
    fn serialize_struct(self, _: &'static str, len: usize) -> Result<Compound<'a>, Never> {
        self.serialize_seq(Some(len))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        len: usize,
    ) -> Result<Compound<'a>, Never> {
        self.path.push(variant.to_string());
        self.serialize_seq(Some(len))
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        self.element(value)
    }
    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        self.element(value)
    }
    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        self.element(value)
    }
    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        self.element(value)
    }
    fn end(self) -> Result<(), Never> {
        self.walker.path.pop();
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Never> {
        // a float key is checked like any float, then shown as the key's JSON text
        self.walker.nested("[key]".into(), key)?;
        let shown = serde_json::to_string(key).unwrap_or_else(|_| "?".into());
        self.key = Some(format!("[{shown}]"));
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Never> {
        let label = self.key.take().unwrap_or_else(|| "[?]".into());
        self.walker.nested(label, value)
    }
    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        value: &T,
    ) -> Result<(), Never> {
        self.walker.nested(name.to_string(), value)
    }
    fn end(self) -> Result<(), Never> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = Never;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        value: &T,
    ) -> Result<(), Never> {
        self.walker.nested(name.to_string(), value)
    }
    fn end(self) -> Result<(), Never> {
        self.walker.path.pop();
        Ok(())
    }
}

/// The lines of `text` (a command's table) that print a non-finite number: the words `NaN`,
/// `inf` or `-inf` as Rust's `Display` writes them.
pub fn non_finite_lines(text: &str) -> Vec<String> {
    text.lines()
        .filter(|line| {
            line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '+'))
                .any(|w| matches!(w.trim_start_matches(['-', '+']), "NaN" | "inf"))
        })
        .map(str::to_string)
        .collect()
}

/// The fields of a `{:#?}` dump of `value` that hold a non-finite float, each as its path of
/// field names (for result types that are not `Serialize`, such as the run summary; elements
/// of a list are shown by the list's name).
pub fn non_finite_debug_fields<T: fmt::Debug>(value: &T) -> Vec<String> {
    let dump = format!("{value:#?}");
    // (indent, field name or "" for a type name or a list element) of the open brackets
    let mut stack: Vec<(usize, String)> = Vec::new();
    let mut bad = Vec::new();
    for line in dump.lines() {
        let indent = line.len() - line.trim_start().len();
        let body = line.trim();
        while stack.last().is_some_and(|(i, _)| *i >= indent) {
            stack.pop();
        }
        let (field, value) = match body.split_once(": ") {
            Some((field, value)) => (field, value),
            None => ("", body),
        };
        let v = value.trim_end_matches(',');
        if matches!(v.trim_start_matches('-'), "NaN" | "inf") {
            let path: Vec<&str> = stack
                .iter()
                .map(|(_, f)| f.as_str())
                .chain([field])
                .filter(|f| !f.is_empty())
                .collect();
            bad.push(format!("{} = {v}", path.join(".")));
        }
        if body.ends_with('{') || body.ends_with('[') || body.ends_with('(') {
            stack.push((indent, field.to_string()));
        }
    }
    bad
}
