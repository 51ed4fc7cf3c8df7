//! `glide check-config FILE`: load and validate, print the verdict, start nothing. The files
//! the config names are checked as `glide run` would use them: the fleet file, and a UAV's
//! MAVLink signing key (readable, not open to group or others, 32 bytes), and the link's
//! fleet keys (`link.key_file`, `link.previous_key_file`: 64 hex digits, mode 600 or
//! stricter). The fleet file's validation refuses duplicate vehicle names and ids.

use std::path::PathBuf;
use std::process::ExitCode;

use glide_runtime::config::ConfigError;

use crate::config::VehicleConfig;

/// Arguments of `glide check-config`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The vehicle config file (TOML).
    file: PathBuf,
}

pub(crate) fn main(args: Args) -> ExitCode {
    let checked = VehicleConfig::load(&args.file).map_err(|e| e.to_string()).and_then(|cfg| {
        let uav = cfg.role() != glide_runtime::config::Role::Ugv;
        match (&cfg.autopilot.signing.key_path, uav) {
            (Some(key), true) => glide_autopilot::signing::SigningKey::load(key)
                .map(|_| cfg)
                .map_err(|e| format!("{}: `autopilot.signing.key_path`: {e}", args.file.display())),
            _ => Ok(cfg),
        }
    });
    let checked = checked.and_then(|cfg| {
        let keys = [("link.key_file", &cfg.link.key_file), ("link.previous_key_file", &cfg.link.previous_key_file)];
        for (key, path) in keys {
            if let Some(path) = path {
                glide_link::load_key_file(path).map_err(|e| format!("{}: `{key}`: {e}", args.file.display()))?;
            }
        }
        Ok(cfg)
    });
    match checked {
        Ok(cfg) => {
            println!(
                "{}: ok (fleet `{}`, vehicle `{}`, role {})",
                args.file.display(),
                cfg.fleet.name,
                cfg.vehicle.name,
                cfg.role().as_str()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(ConfigError::EXIT_CODE)
        }
    }
}
