//! Reading a TOML file into a validated config type.

use std::path::Path;

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

use crate::{ConfigError, ConfigErrorKind, Override, Validate, Validator};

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
    parse_toml_with_then(path, src, &[], complete)
}

/// [`load_toml_then`] with `overrides` laid over the file's contents before it is read as a
/// `T` (`glide run --set`); problems in an override name its key path.
pub fn load_toml_with_then<T: DeserializeOwned + Validate>(
    path: &Path,
    overrides: &[Override],
    complete: impl FnOnce(&mut T) -> Result<(), ConfigError>,
) -> Result<T, ConfigError> {
    let src = std::fs::read_to_string(path).map_err(|e| ConfigError {
        file: path.to_owned(),
        key_path: String::new(),
        line: None,
        kind: ConfigErrorKind::Io,
        message: format!("cannot read: {e}"),
    })?;
    parse_toml_with_then(path, &src, overrides, complete)
}

/// [`parse_toml_then`] with `overrides` laid over `src`.
pub fn parse_toml_with_then<T: DeserializeOwned + Validate>(
    path: &Path,
    src: &str,
    overrides: &[Override],
    complete: impl FnOnce(&mut T) -> Result<(), ConfigError>,
) -> Result<T, ConfigError> {
    let err = |key_path: String, line: Option<usize>, kind, message: String| ConfigError {
        file: path.to_owned(),
        key_path,
        line,
        kind,
        message,
    };
    let syntax = |e: toml::de::Error| {
        let line = e.span().map(|s| line_at(src, s.start));
        err(String::new(), line, ConfigErrorKind::Syntax, e.message().trim().to_owned())
    };
    let overridden = |key_path: &str| {
        overrides.iter().any(|o| key_path == o.key_path || key_path.starts_with(&format!("{}.", o.key_path)))
    };
    let deserialized = if overrides.is_empty() {
        serde_path_to_error::deserialize(toml::Deserializer::parse(src).map_err(syntax)?)
    } else {
        let mut doc: toml::Table = toml::from_str(src).map_err(syntax)?;
        for o in overrides {
            o.apply(&mut doc)
                .map_err(|m| err(o.key_path.clone(), None, ConfigErrorKind::WrongType, format!("--set: {m}")))?;
        }
        serde_path_to_error::deserialize(toml::Value::Table(doc))
    };
    let mut value: T = deserialized.map_err(|e| {
        let key_path = e.path().to_string();
        let key_path = if key_path == "." { String::new() } else { key_path };
        let inner = e.into_inner();
        let mut message = inner.message().trim().to_owned();
        let kind =
            if message.starts_with("unknown field") { ConfigErrorKind::UnknownKey } else { ConfigErrorKind::WrongType };
        if overridden(&key_path) {
            message = format!("--set {key_path}: {message}");
        }
        let line = inner.span().map(|s| line_at(src, s.start)).or_else(|| line_of_key_path(src, &key_path));
        err(key_path, line, kind, message)
    })?;
    complete(&mut value)?;
    let mut v = Validator::new();
    value.validate(&mut v);
    match v.into_problems().into_iter().next() {
        Some((key_path, message)) => {
            let (line, message) = if overridden(&key_path) {
                (None, format!("--set {key_path}: {message}"))
            } else {
                (line_of_key_path(src, &key_path), message)
            };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::UgvParams;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        ugv: UgvParams,
    }

    impl Validate for Doc {
        fn validate(&self, v: &mut Validator) {
            v.section("ugv", &self.ugv);
        }
    }

    fn load(src: &str, settings: &[&str]) -> Result<Doc, ConfigError> {
        let path = Path::new("v.toml");
        let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
        let overrides = crate::parse_overrides(path, &settings)?;
        parse_toml_with_then(path, src, &overrides, |_| Ok(()))
    }

    #[test]
    fn an_override_replaces_the_files_value_and_is_validated_as_written_there() {
        let src = "[ugv]\nmax_speed_mps = 3.0\n";
        assert_eq!(load(src, &[]).unwrap().ugv.max_speed_mps, 3.0);
        assert_eq!(load(src, &["ugv.max_speed_mps=2.0"]).unwrap().ugv.max_speed_mps, 2.0);
        let e = load(src, &["ugv.max_speed_mps=20.0"]).unwrap_err();
        assert_eq!((e.kind, e.key_path.as_str(), e.line), (ConfigErrorKind::OutOfRange, "ugv.max_speed_mps", None));
        assert!(e.message.starts_with("--set ugv.max_speed_mps:"), "{e}");
        let e = load(src, &["ugv.no_such_key=1"]).unwrap_err();
        assert_eq!(e.kind, ConfigErrorKind::UnknownKey, "{e}");
        let e = load(src, &["ugv.max_speed_mps=fast"]).unwrap_err();
        assert_eq!((e.kind, e.key_path.as_str()), (ConfigErrorKind::WrongType, "ugv.max_speed_mps"), "{e}");
        let e = load(src, &["ugv"]).unwrap_err();
        assert!(e.message.contains("KEY=VALUE"), "{e}");
    }

    #[test]
    fn the_files_own_problems_keep_their_line_under_overrides() {
        let e = load("[ugv]\nwidth_m = 99.0\n", &["ugv.max_speed_mps=2.0"]).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("ugv.width_m", Some(2)), "{e}");
    }
}
