//! Configuration: typed sections, validation at load, errors that name the file, the key
//! path and the line.
//!
//! Every section is a `serde` struct with `#[serde(deny_unknown_fields, default)]`, units in
//! its field names (`max_speed_mps`, `lead_offset_m`) and a [`Validate`] impl for ranges and
//! cross-field rules. [`load_toml`] parses a file into any such type and turns each kind of
//! problem (syntax, unknown key, wrong type, out-of-range value) into one [`ConfigError`].
//! The `glide` binary exits with code 2 on any of them, before anything starts.
//!
//! Nothing here needs a runtime: the actor cores, the roles' wiring and the lock-step
//! simulator read their parameters from this crate; `glide_runtime::config` re-exports it
//! for the shells and the binary.

#![warn(missing_docs, unreachable_pub)]

mod error;
mod fleet;
mod load;
mod overrides;
mod validate;
mod vehicle;

pub use error::{ConfigError, ConfigErrorKind};
pub use fleet::{Datum, FleetConfig, Role, VehicleEntry};
pub use load::{
    line_of_key_path, load_toml, load_toml_then, load_toml_with_then, parse_toml, parse_toml_then, parse_toml_with_then,
};
pub use overrides::{parse_overrides, Override};
pub use validate::{Validate, Validator};
pub use vehicle::UgvParams;
