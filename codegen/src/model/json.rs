//! A cursor over a JSON document that knows its own path, so every error is located.

use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// A JSON value together with the file it came from and its path in the document.
#[derive(Clone, Copy)]
pub struct Cursor<'a> {
    /// The file the document came from.
    pub file: &'a str,
    /// The value under the cursor.
    pub value: &'a Value,
    path: &'a Path<'a>,
}

/// A JSON path as a linked list of steps, cheap to extend while descending.
pub enum Path<'a> {
    /// The document itself.
    Root,
    /// A member of an object.
    Key(&'a Path<'a>, &'a str),
    /// An element of an array.
    Index(&'a Path<'a>, usize),
}

impl Path<'_> {
    fn render(&self) -> String {
        match self {
            Path::Root => String::new(),
            Path::Key(parent, key) => {
                let p = parent.render();
                if p.is_empty() {
                    (*key).to_string()
                } else {
                    format!("{p}.{key}")
                }
            }
            Path::Index(parent, i) => format!("{}[{i}]", parent.render()),
        }
    }
}

impl<'a> Cursor<'a> {
    /// A cursor at the root of a document.
    pub fn root(file: &'a str, value: &'a Value) -> Cursor<'a> {
        Cursor { file, value, path: &Path::Root }
    }

    /// The rendered JSON path of this value.
    pub fn path(&self) -> String {
        self.path.render()
    }

    /// An error located at this value.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error { file: self.file.to_string(), path: self.path(), message: message.into() }
    }

    /// An error located at the member `key` of this object.
    pub fn error_at(&self, key: &str, message: impl Into<String>) -> Error {
        Error { file: self.file.to_string(), path: Path::Key(self.path, key).render(), message: message.into() }
    }

    /// Calls `f` with the cursor of a member that must be present.
    pub fn field<R>(&self, key: &str, f: impl FnOnce(Cursor<'_>) -> Result<R>) -> Result<R> {
        let map = self.object()?;
        match map.get(key) {
            Some(v) => f(Cursor { file: self.file, value: v, path: &Path::Key(self.path, key) }),
            None => Err(self.error(format!("missing field `{key}`"))),
        }
    }

    /// Calls `f` with the cursor of a member if it is present.
    pub fn optional<R>(&self, key: &str, f: impl FnOnce(Cursor<'_>) -> Result<R>) -> Result<Option<R>> {
        let map = self.object()?;
        match map.get(key) {
            Some(v) => f(Cursor { file: self.file, value: v, path: &Path::Key(self.path, key) }).map(Some),
            None => Ok(None),
        }
    }

    /// Calls `f` with each element of an array.
    pub fn each<R>(&self, mut f: impl FnMut(Cursor<'_>) -> Result<R>) -> Result<Vec<R>> {
        let items = self
            .value
            .as_array()
            .ok_or_else(|| self.error(format!("expected an array, found {}", kind(self.value))))?;
        items
            .iter()
            .enumerate()
            .map(|(i, v)| f(Cursor { file: self.file, value: v, path: &Path::Index(self.path, i) }))
            .collect()
    }

    /// Calls `f` with each member of an object, in the document's key order.
    pub fn members<R>(&self, mut f: impl FnMut(&str, Cursor<'_>) -> Result<R>) -> Result<Vec<R>> {
        let map = self.object()?;
        map.iter().map(|(k, v)| f(k, Cursor { file: self.file, value: v, path: &Path::Key(self.path, k) })).collect()
    }

    /// The value as an object.
    pub fn object(&self) -> Result<&'a Map<String, Value>> {
        self.value.as_object().ok_or_else(|| self.error(format!("expected an object, found {}", kind(self.value))))
    }

    /// The value as a string.
    pub fn str(&self) -> Result<&'a str> {
        self.value.as_str().ok_or_else(|| self.error(format!("expected a string, found {}", kind(self.value))))
    }

    /// The value as a finite number.
    pub fn number(&self) -> Result<f64> {
        let v =
            self.value.as_f64().ok_or_else(|| self.error(format!("expected a number, found {}", kind(self.value))))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error("expected a finite number"))
        }
    }

    /// A boolean.
    pub fn bool(&self) -> Result<bool> {
        self.value.as_bool().ok_or_else(|| self.error(format!("expected true or false, found {}", kind(self.value))))
    }

    /// Refuses members other than `allowed`, suggesting the closest valid name.
    pub fn only(&self, allowed: &[&str]) -> Result<()> {
        for key in self.object()?.keys() {
            if !allowed.contains(&key.as_str()) {
                // The closest name where one is close, else every name the object takes.
                let hint = closest(key, allowed)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_else(|| format!(" (known: {})", allowed.join(", ")));
                let here = Cursor { file: self.file, value: self.value, path: &Path::Key(self.path, key) };
                return Err(here.error(format!("unknown field `{key}`{hint}")));
            }
        }
        Ok(())
    }
}

/// Parses a JSON document, refusing a key given twice in one object (serde_json would keep
/// the last silently, so a typo'd override would pass unseen).
pub fn parse_document(file: &str, text: &str) -> Result<Value> {
    let located = |e: serde_json::Error| Error {
        file: file.to_string(),
        path: String::new(),
        message: format!("invalid JSON at line {} column {}: {}", e.line(), e.column(), strip_position(&e.to_string())),
    };
    let mut de = serde_json::Deserializer::from_str(text);
    serde::de::Deserializer::deserialize_any(&mut de, NoDuplicates).map_err(located)?;
    de.end().map_err(located)?;
    serde_json::from_str(text).map_err(located)
}

/// serde_json appends " at line L column C"; the message already says where.
fn strip_position(msg: &str) -> &str {
    msg.rfind(" at line ").map_or(msg, |i| &msg[..i])
}

/// Walks a document and fails on the first duplicate key.
struct NoDuplicates;

impl<'de> serde::de::DeserializeSeed<'de> for NoDuplicates {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> std::result::Result<(), D::Error> {
        d.deserialize_any(NoDuplicates)
    }
}

impl<'de> serde::de::Visitor<'de> for NoDuplicates {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<(), A::Error> {
        while seq.next_element_seed(NoDuplicates)?.is_some() {}
        Ok(())
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> std::result::Result<(), A::Error> {
        let mut seen = std::collections::HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if !seen.insert(key.clone()) {
                let shown: String = key.chars().take(60).collect();
                return Err(serde::de::Error::custom(format!("duplicate key `{}`", shown.escape_debug())));
            }
            map.next_value_seed(NoDuplicates)?;
        }
        Ok(())
    }
}

/// The JSON type of a value, for error messages.
pub fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The candidate closest to `word` by edit distance, if it is close enough to be a typo.
pub fn closest<'c>(word: &str, candidates: &[&'c str]) -> Option<&'c str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min()
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}
