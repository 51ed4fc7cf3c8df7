//! `glide hold`: the operator's hold of a running vehicle. The tree engages its safe state
//! now (the UGV brakes and holds the brake, a UAV holds position) and stops its actors until
//! `glide reset`; the vehicle process may still be stopped while it holds.

use std::process::ExitCode;

use glide_runtime::control::Request;

use super::status::Target;

/// Arguments of `glide hold`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    target: Target,
}

pub(crate) fn main(args: Args) -> ExitCode {
    match args.target.ask(&Request::Hold) {
        Ok(_) => {
            println!("safe state engaged by the operator; `glide reset` releases it");
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}
