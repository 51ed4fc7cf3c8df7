//! `glide engage`: the safety driver's engage of a running ground vehicle. Drive-by-wire
//! asks PACMOD to enable (PACMOD's own checks apply: ready, no fault, e-stop released, no
//! human on the controls); refused on a UAV, while the safe state holds, or before PACMOD
//! has reported its firmware.

use std::process::ExitCode;

use glide_runtime::control::Request;

use super::status::Target;

/// Arguments of `glide engage`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    target: Target,
}

pub(crate) fn main(args: Args) -> ExitCode {
    match args.target.ask(&Request::Engage) {
        Ok(_) => {
            println!("engage requested; `glide status` shows drive-by-wire's mode");
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}
