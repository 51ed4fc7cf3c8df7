//! `glide run --config FILE [--simulate]`: the vehicle's fleet supervisor.
//!
//! Builds the role's tree, opens the control socket, starts the tree, and runs until
//! SIGINT or SIGTERM; then stops every actor in reverse start order and exits 0. While the
//! safe state is held it refuses to exit (the vehicle may be moving): `glide reset` first.
//!
//! The inter-vehicle link is the one `[link]` names: the Zenoh link through the durable
//! outbox (its operator view is the panel `link`, its alarms `link/…`), or the in-process
//! hub with this vehicle alone on it.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::SystemTime;

use glide_runtime::config::ConfigError;
use glide_runtime::control::ControlServer;
use glide_runtime::sd_notify::SystemdNotifier;
use glide_runtime::supervisor::SupervisionTree;
use glide_runtime::supervisor::{Hardware, Readiness, ShutdownError, TreeMode};
use tokio::signal::unix::{signal, SignalKind};

use crate::config::VehicleConfig;
use crate::tree;

/// Arguments of `glide run`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// The vehicle config file (TOML).
    #[arg(long)]
    config: PathBuf,
    /// Replace every hardware adapter with its simulated twin.
    #[arg(long)]
    simulate: bool,
    /// Where the control socket goes (overrides `supervisor.runtime_dir`).
    #[arg(long)]
    runtime_dir: Option<PathBuf>,
    /// Lay `KEY=VALUE` over the config file (a dotted key path and a TOML value; a bare word
    /// is a string), validated as if written there; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

pub(crate) fn main(args: Args) -> ExitCode {
    let cfg = match VehicleConfig::load_or_exit(&args.config, &args.set) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().thread_name("glide").build() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    runtime.block_on(run(cfg, args))
}

async fn run(cfg: VehicleConfig, args: Args) -> ExitCode {
    let hardware = if args.simulate { Hardware::Simulated } else { Hardware::Real };
    let link = match crate::link::build(&cfg).await {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: link: {e}");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    };
    let boot_epoch = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let vehicle = match tree::build(&cfg, link.link.clone(), hardware, boot_epoch) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    };
    let (mut sigterm, mut sigint) = match (signal(SignalKind::terminate()), signal(SignalKind::interrupt())) {
        (Ok(t), Ok(i)) => (t, i),
        _ => {
            eprintln!("error: cannot install signal handlers");
            return ExitCode::FAILURE;
        }
    };
    // The socket first: a second process for the same vehicle must fail before it starts
    // any actuator.
    let socket = super::status::socket_of(&cfg, args.runtime_dir.clone());
    let control = Arc::new(crate::control::VehicleControl::new(vehicle.tree.clone(), vehicle.dbw.clone()));
    let server = match ControlServer::bind(&socket, control) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Some(zenoh) = &link.zenoh {
        zenoh.attach(vehicle.tree.alarms().clone(), vehicle.tree.panels().clone());
    }
    if let Err(e) = vehicle.tree.start().await {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    tracing::info!(
        vehicle = %cfg.vehicle.name,
        role = cfg.role().as_str(),
        hardware = hardware.as_str(),
        socket = %server.path().display(),
        "vehicle running"
    );
    // systemd (Type=notify, WatchdogSec=): ready once nothing is warming (a detector's
    // model load); pings only while the tree answers.
    let notifier = SystemdNotifier::from_env();
    let ready = tokio::spawn(report_ready(notifier.clone(), vehicle.readiness.clone()));
    let watchdog = tokio::spawn(watchdog(notifier.clone(), vehicle.tree.clone()));
    loop {
        let which = tokio::select! {
            _ = sigterm.recv() => "SIGTERM",
            _ = sigint.recv() => "SIGINT",
        };
        tracing::info!(signal = which, "stopping");
        let _ = notifier.stopping();
        match vehicle.tree.shutdown().await {
            Ok(()) | Err(ShutdownError::NotRunning) => break,
            Err(ShutdownError::SafeStateHeld) => {
                let _ = notifier.status("refusing to exit: safe state held; `glide reset` first");
                tracing::error!(
                    "refusing to exit: the safe state is held and the vehicle may be moving; \
                     reset it with `glide reset`, then stop again"
                );
            }
        }
    }
    watchdog.abort();
    ready.abort();
    debug_assert_ne!(vehicle.tree.mode(), TreeMode::SafeState);
    if let Some(rec) = &vehicle.recording {
        match rec.close() {
            Ok(Some(path)) => tracing::info!(file = %path.display(), "recording closed"),
            Ok(None) => {}
            Err(e) => tracing::error!(error = %e, "the recording's last file could not be finished"),
        }
    }
    drop(server);
    if let Some(zenoh) = &link.zenoh {
        zenoh.close().await;
    }
    tracing::info!("stopped");
    ExitCode::SUCCESS
}

/// Tell systemd and the operator that the vehicle is ready, once nothing it waits for is
/// pending.
async fn report_ready(notifier: SystemdNotifier, readiness: Readiness) {
    let pending = readiness.pending();
    if !pending.is_empty() {
        tracing::info!(waiting_for = ?pending, "vehicle not ready yet");
    }
    readiness.wait().await;
    tracing::info!("vehicle ready");
    if let Err(e) = notifier.ready() {
        tracing::warn!(error = %e, "cannot notify systemd");
    }
}

/// The systemd watchdog loop: each ping waits for the root supervisor to answer a probe
/// from its mailbox within half the ping interval, so a wedged supervisor or a starved
/// runtime withholds the ping and systemd restarts the process. It keeps pinging while the
/// safe state is held (the process must stay up then).
async fn watchdog(notifier: SystemdNotifier, tree: Arc<SupervisionTree>) {
    let budget = notifier.ping_interval().unwrap_or_default() / 2;
    notifier
        .run_watchdog(|| {
            let tree = tree.clone();
            async move { tree.ping(budget).await }
        })
        .await;
}
