//! Range and consistency checks after parsing.

/// A config section that can check its own values.
pub trait Validate {
    /// Report every problem to `v`; keys are relative to this section.
    fn validate(&self, v: &mut Validator);
}

/// Collects problems with their key paths while sections validate themselves.
#[derive(Debug, Default)]
pub struct Validator {
    prefix: Vec<String>,
    problems: Vec<(String, String)>,
}

impl Validator {
    /// An empty validator at the document root.
    pub fn new() -> Self {
        Self::default()
    }

    /// Validate `section` under the key `name`.
    pub fn section<T: Validate + ?Sized>(&mut self, name: &str, section: &T) {
        self.prefix.push(name.to_owned());
        section.validate(self);
        self.prefix.pop();
    }

    /// Validate each element of an array of tables under `name[i]`.
    pub fn each<T: Validate>(&mut self, name: &str, items: &[T]) {
        for (i, item) in items.iter().enumerate() {
            self.section(&format!("{name}[{i}]"), item);
        }
    }

    /// Require `min <= value <= max` (and finiteness).
    pub fn range(&mut self, key: &str, value: f64, min: f64, max: f64) {
        if !(value.is_finite() && value >= min && value <= max) {
            self.fail(key, format!("{value} is out of range: expected {min} ..= {max}"));
        }
    }

    /// Require `value > 0` and finite.
    pub fn positive(&mut self, key: &str, value: f64) {
        if !(value.is_finite() && value > 0.0) {
            self.fail(key, format!("{value} is out of range: expected a positive number"));
        }
    }

    /// Require `ok`, or report `message` at `key`.
    pub fn check(&mut self, key: &str, ok: bool, message: impl Into<String>) {
        if !ok {
            self.fail(key, message.into());
        }
    }

    /// Report a problem at `key` (relative to the current section).
    pub fn fail(&mut self, key: &str, message: String) {
        let mut path = self.prefix.join(".");
        if !key.is_empty() {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(key);
        }
        self.problems.push((path, message));
    }

    /// The problems found: (key path, message).
    pub fn into_problems(self) -> Vec<(String, String)> {
        self.problems
    }
}
