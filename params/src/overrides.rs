//! Settings laid over a config file from the command line (`glide run --set KEY=VALUE`):
//! one dotted key path and one TOML value each, applied in order, validated with the file
//! as if written in it.

use std::path::Path;

use crate::{ConfigError, ConfigErrorKind};

/// One `KEY=VALUE` setting: a dotted key path into the file's tables and a TOML value (a
/// bare word that is not valid TOML is taken as a string: `--set live.world=worlds/u.toml`).
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// `a.b.c`.
    pub key_path: String,
    /// The value to set.
    pub value: toml::Value,
}

impl Override {
    /// Parse `KEY=VALUE`.
    pub fn parse(setting: &str) -> Result<Self, String> {
        let (key, value) =
            setting.split_once('=').ok_or_else(|| format!("`{setting}` is not KEY=VALUE (e.g. planner.lambda=2.5)"))?;
        let key = key.trim();
        let valid_segment =
            |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if !key.split('.').all(valid_segment) {
            return Err(format!("`{key}` is not a dotted key path of letters, digits, '_' and '-'"));
        }
        let value = value.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}")).ok().and_then(|mut t| t.remove("v"));
        let value = match parsed {
            Some(v) => v,
            None if !value.is_empty() && !value.contains(['"', '\'', '[', '{', '\n']) => {
                toml::Value::String(value.to_owned())
            }
            None => return Err(format!("`{value}` is not a TOML value")),
        };
        Ok(Self { key_path: key.to_owned(), value })
    }

    /// Set the value in `doc`, creating the tables on its way; an error when the path runs
    /// through a value that is not a table.
    pub fn apply(&self, doc: &mut toml::Table) -> Result<(), String> {
        let mut segments: Vec<&str> = self.key_path.split('.').collect();
        let last = segments.pop().unwrap_or_default();
        let mut table = doc;
        for (i, segment) in segments.iter().enumerate() {
            let entry = table.entry(segment.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                _ => return Err(format!("`{}` is not a table", segments[..=i].join("."))),
            };
        }
        table.insert(last.to_owned(), self.value.clone());
        Ok(())
    }
}

/// Parse every setting of `settings`, or the config error naming the first bad one.
pub fn parse_overrides(path: &Path, settings: &[String]) -> Result<Vec<Override>, ConfigError> {
    settings
        .iter()
        .map(|s| {
            Override::parse(s).map_err(|message| ConfigError {
                file: path.to_owned(),
                key_path: s.split_once('=').map(|(k, _)| k.trim().to_owned()).unwrap_or_default(),
                line: None,
                kind: ConfigErrorKind::Syntax,
                message: format!("--set: {message}"),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_toml_and_bare_words_are_strings() {
        let o = Override::parse("planner.lambda = 2.5").unwrap();
        assert_eq!((o.key_path.as_str(), o.value), ("planner.lambda", toml::Value::Float(2.5)));
        assert_eq!(Override::parse("live.world=w/u.toml").unwrap().value, toml::Value::String("w/u.toml".into()));
        assert_eq!(Override::parse("a.b=[1, 2]").unwrap().value, toml::Value::Array(vec![1.into(), 2.into()]));
        assert_eq!(Override::parse("a=true").unwrap().value, toml::Value::Boolean(true));
        assert!(Override::parse("no-equals").is_err());
        assert!(Override::parse("a..b=1").is_err());
        assert!(Override::parse("a=[1,").is_err());
    }

    #[test]
    fn apply_creates_tables_and_refuses_to_descend_into_a_value() {
        let mut doc: toml::Table = toml::from_str("[live]\nrate_hz = 50.0\nname = \"x\"\n").unwrap();
        Override::parse("live.camera=true").unwrap().apply(&mut doc).unwrap();
        Override::parse("autopilot.mission.enabled=true").unwrap().apply(&mut doc).unwrap();
        assert_eq!(doc["live"]["camera"], toml::Value::Boolean(true));
        assert_eq!(doc["live"]["rate_hz"], toml::Value::Float(50.0));
        assert_eq!(doc["autopilot"]["mission"]["enabled"], toml::Value::Boolean(true));
        let err = Override::parse("live.name.x=1").unwrap().apply(&mut doc).unwrap_err();
        assert!(err.contains("`live.name` is not a table"), "{err}");
    }
}
