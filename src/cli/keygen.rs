//! `glide keygen --out FILE`: write a new random fleet key (64 hex digits) with mode 600.
//! Refuses to overwrite a file; never prints the key.

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `glide keygen`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The key file to create (it must not exist).
    #[arg(long)]
    out: PathBuf,
}

pub(crate) fn main(args: Args) -> ExitCode {
    match glide_link::keygen(&args.out) {
        Ok(_) => {
            println!("{}: new fleet key written (mode 600); copy it to every vehicle of the fleet", args.out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
