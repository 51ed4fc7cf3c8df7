//! Reading a TOML file into a validated config type.

use std::path::Path;

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

use crate::{ConfigError, ConfigErrorKind, Validate, Validator};

/// Read, parse and validate `path` as a `T`.
pub fn load_toml<T: DeserializeOwned + Validate>(path: &Path) -> Result<T, ConfigError> {
    load_toml_then(path, |_| Ok(()))
}

/// Parse and validate `src` (the contents of `path`) as a `T`.
pub fn parse_toml<T: DeserializeOwned + Validate>(path: &Path, src: &str) -> Result<T, ConfigError> {
    parse_toml_then(path, src, |_| Ok(()))
}

/// Read `path` as a `T`, let `complete` fill in what the file refers to (another file it
/// names, say), then validate the whole.
pub fn load_toml_then<T: DeserializeOwned + Validate>(
    path: &Path,
    complete: impl FnOnce(&mut T) -> Result<(), ConfigError>,
) -> Result<T, ConfigError> {
    let src = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.to_owned(),
        key_path: String::new(),
        line: None,
        kind: ConfigErrorKind::Io,
        message: format!("cannot read: {e}"),
    })?;
    parse_toml_then(path, &src, complete)
}

/// [`parse_toml`] with [`load_toml_then`]'s `complete` step between parsing and validation.
pub fn parse_toml_then<T: DeserializeOwned + Validate>(
    path: &Path,
    src: &str,
    complete: impl FnOnce(&mut T) -> Result<(), ConfigError>,
) -> Result<T, ConfigError> {
    let err = |key_path: String, line: Option<usize>, kind, message: String| ConfigError {
        file: path.to_owned(),
        key_path,
        line,
        kind,
        message,
    };
    let de = toml::Deserializer::parse(src).map_err(|e| {
        let line = e.span().map(|s| line_at(src, s.start));
        err(String::new(), line, ConfigErrorKind::Syntax, e.message().trim().to_owned())
    })?;
    let mut value: T = serde_path_to_error::deserialize(de).map_err(|e| {
        let key_path = e.path().to_string();
        let key_path = if key_path == "." { String::new() } else { key_path };
        let inner = e.into_inner();
        let message = inner.message().trim().to_owned();
        let kind =
            if message.starts_with("unknown field") { ConfigErrorKind::UnknownKey } else { ConfigErrorKind::WrongType };
        let line = inner.span().map(|s| line_at(src, s.start)).or_else(|| line_of_key_path(src, &key_path));
        err(key_path, line, kind, message)
    })?;
    complete(&mut value)?;
    let mut v = Validator::new();
    value.validate(&mut v);
    match v.into_problems().into_iter().next() {
        Some((key_path, message)) => {
            let line = line_of_key_path(src, &key_path);
            Err(err(key_path, line, ConfigErrorKind::OutOfRange, message))
        }
        None => Ok(value),
    }
}

/// The 1-based line where `key_path` (`a.b[2].c`) is written in `src`; for a key that is
/// absent (a default), the line of its nearest present parent.
pub fn line_of_key_path(src: &str, key_path: &str) -> Option<usize> {
    let root = DeTable::parse(src).ok()?;
    let mut table: &DeTable<'_> = root.get_ref();
    let mut best: Option<usize> = None;
    for segment in key_path.split('.').filter(|s| !s.is_empty()) {
        let (name, index) = match segment.split_once('[') {
            Some((name, rest)) => (name, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (segment, None),
        };
        let Some((key, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            break;
        };
        best = Some(key.span().start);
        let mut value = value;
        if let Some(i) = index {
            match value.get_ref() {
                DeValue::Array(items) => {
                    let Some(item) = items.as_ref().get(i) else {
                        break;
                    };
                    best = Some(item.span().start);
                    value = item;
                }
                _ => break,
            }
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    best.map(|offset| line_at(src, offset))
}

fn line_at(src: &str, offset: usize) -> usize {
    src.as_bytes()[..offset.min(src.len())].iter().filter(|&&b| b == b'\n').count() + 1
}
