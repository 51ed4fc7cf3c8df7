//! `glide __isolated-child --child NAME --config FILE [--set KEY=VALUE…]` (hidden): host one actor's core for
//! the supervisor that started this process (`isolation = "process"`). Not for operators:
//! the supervisor passes the child's name and service prefix in the environment as well and
//! restarts the process whenever it ends.

use std::path::PathBuf;
use std::process::ExitCode;

use glide_runtime::isolation::{run_child, ChildArgs};

use crate::config::VehicleConfig;

/// Arguments of the hidden subcommand.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The hosted actor (one of the isolatable ones).
    #[arg(long)]
    child: String,
    /// The vehicle's config file (the supervisor's own).
    #[arg(long)]
    config: PathBuf,
    /// The supervisor's `--set` settings.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

pub(crate) fn main(args: Args) -> ExitCode {
    let cfg = match VehicleConfig::load_or_exit(&args.config, &args.set) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let env = match ChildArgs::from_env() {
        Ok(a) if a.name == args.child => a,
        Ok(a) => {
            eprintln!("error: started as `{}` but the supervisor's environment names `{}`", args.child, a.name);
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let Some(mut actor) = crate::isolation::host(&cfg, &args.child) else {
        eprintln!("error: `{}` cannot run in its own process", args.child);
        return ExitCode::FAILURE;
    };
    match run_child(&env, &crate::isolation::channel(&cfg, &args.child), actor.as_mut()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(child = %args.child, error = %e, "isolated child failed");
            ExitCode::FAILURE
        }
    }
}
