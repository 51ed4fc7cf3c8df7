//! `glide`: the GLIDE fleet supervisor, operator tools and simulator.
//!
//! One `glide run` process per vehicle supervises that vehicle's actors; `glide sim` runs a
//! lock-step simulated mission (the default main job); `glide check-config` validates a
//! config file and nothing else.

#![warn(missing_docs, unreachable_pub)]

mod cli;
mod config;
#[cfg(test)]
mod conformance;
mod control;
mod fleet;
mod inbox;
mod isolation;
mod link;
mod png;
mod recording;
mod tree;
mod uav;
mod ugv;

use std::process::ExitCode;
use std::sync::OnceLock;

use clap::{Parser, Subcommand, ValueEnum};
use glide_runtime::telemetry::{self, LogFormat};

/// The GLIDE fleet runtime.
#[derive(Debug, Parser)]
#[command(name = "glide", version, about = "GLIDE cooperative aerial-ground search-and-rescue runtime")]
struct Cli {
    /// Log level or filter (e.g. `info`, `glide=debug`); `RUST_LOG` overrides it.
    #[arg(long, global = true, default_value = "info")]
    log_level: String,
    /// Log line format.
    #[arg(long, global = true, value_enum, default_value_t = LogFormatArg::Human)]
    log_format: LogFormatArg,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum LogFormatArg {
    Human,
    Json,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a vehicle config file and exit (0 valid, 2 invalid).
    CheckConfig(cli::check_config::Args),
    /// Write a new fleet key file (mode 600) for the inter-vehicle link.
    Keygen(cli::keygen::Args),
    /// Run this vehicle's supervised actor tree until SIGINT/SIGTERM.
    Run(cli::run::Args),
    /// Show every actor of a running vehicle: state, incarnation, restarts, lost messages.
    Status(cli::status::Args),
    /// Fault injection: make an actor of a running vehicle fail as a panic would.
    Kill(cli::kill::Args),
    /// Operator reset of a vehicle holding its safe state.
    Reset(cli::reset::Args),
    /// Operator hold: the vehicle engages its safe state now (brake, hold position).
    Hold(cli::hold::Args),
    /// The safety driver's engage: a ground vehicle's drive-by-wire takes control.
    Engage(cli::engage::Args),
    /// Run one lock-step simulated mission, print its summary and write its picture.
    Sim(cli::sim::Args),
    /// Feed a flight recording's core inputs through the cores again and check every output.
    Replay(cli::replay::Args),
    /// Reproduce the paper's Table I on generated worlds (or Table II on its hardware
    /// scenes), over all cores; write the table, its chart and a trajectories picture.
    Ablation(cli::ablation::Args),
    /// Run the detector on one image: print the detections or draw them.
    Detect(cli::detect::Args),
    /// The whole fleet on this host: three vehicle processes against the simulated world,
    /// judged, summarised and drawn (`glide fleet stop` ends a running one).
    Fleet(cli::fleet::Args),
    /// Host one process-isolated actor for its supervisor (started by `glide run`).
    #[command(name = "__isolated-child", hide = true)]
    IsolatedChild(cli::isolated_child::Args),
}

/// This process's log settings as arguments, for the child processes it starts.
static LOG_ARGS: OnceLock<[String; 4]> = OnceLock::new();

/// The log arguments children get (`--log-level L --log-format F`).
pub(crate) fn log_args() -> Vec<String> {
    LOG_ARGS.get().map(|a| a.to_vec()).unwrap_or_default()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let format = match cli.log_format {
        LogFormatArg::Human => LogFormat::Human,
        LogFormatArg::Json => LogFormat::Json,
    };
    // The simulator steps the autopilot bridge thousands of times: its per-flight info
    // lines (arming, offboard) would bury the summary, so simulations log warnings only
    // unless a level is asked for.
    let simulating = matches!(cli.command, Command::Sim(_) | Command::Ablation(_));
    let level = if simulating && cli.log_level == "info" { "warn" } else { cli.log_level.as_str() };
    telemetry::init(level, format);
    let format_arg = match cli.log_format {
        LogFormatArg::Human => "human",
        LogFormatArg::Json => "json",
    };
    let _ = LOG_ARGS.set(["--log-level".into(), cli.log_level.clone(), "--log-format".into(), format_arg.into()]);
    match cli.command {
        Command::CheckConfig(args) => cli::check_config::main(args),
        Command::Keygen(args) => cli::keygen::main(args),
        Command::Run(args) => cli::run::main(args),
        Command::Status(args) => cli::status::main(args),
        Command::Kill(args) => cli::kill::main(args),
        Command::Reset(args) => cli::reset::main(args),
        Command::Hold(args) => cli::hold::main(args),
        Command::Engage(args) => cli::engage::main(args),
        Command::Sim(args) => cli::sim::main(args),
        Command::Replay(args) => cli::replay::main(args),
        Command::Ablation(args) => cli::ablation::main(args),
        Command::Detect(args) => cli::detect::main(args),
        Command::Fleet(args) => cli::fleet::main(args),
        Command::IsolatedChild(args) => cli::isolated_child::main(args),
    }
}
