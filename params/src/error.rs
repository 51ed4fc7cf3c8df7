//! The one error type of configuration loading.

use std::fmt;
use std::path::PathBuf;

/// What kind of problem a config file has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigErrorKind {
    /// The file could not be read.
    Io,
    /// Not valid TOML.
    Syntax,
    /// A key the schema does not know.
    UnknownKey,
    /// A value of the wrong type, or a missing required key.
    WrongType,
    /// A value outside its allowed range, or inconsistent with another.
    OutOfRange,
}

/// A problem in a config file, located as precisely as the file allows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    /// The file.
    pub file: PathBuf,
    /// Dotted key path (`planner.lambda`, `supervisor.children[2].restart`); empty for the
    /// whole file.
    pub key_path: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// What kind of problem.
    pub kind: ConfigErrorKind,
    /// What is wrong, for a person.
    pub message: String,
}

impl ConfigError {
    /// The process exit code for configuration errors.
    pub const EXIT_CODE: u8 = 2;
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if !self.key_path.is_empty() {
            write!(f, ": `{}`", self.key_path)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ConfigError {}
