//! `glide status [--json]`: ask a running vehicle process for every actor's state.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use glide_runtime::config::ConfigError;
use glide_runtime::control::{self, Request, Response};
use glide_runtime::supervisor::TreeStatus;

use crate::config::VehicleConfig;

/// How long an operator tool waits for the vehicle process.
const TIMEOUT: Duration = Duration::from_secs(10);

/// Which running vehicle to talk to: its config (the socket is derived from the fleet and
/// vehicle names) or the socket itself.
#[derive(Debug, clap::Args)]
pub(crate) struct Target {
    /// The vehicle's config file.
    #[arg(long, required_unless_present = "socket")]
    config: Option<PathBuf>,
    /// The control socket (instead of deriving it from --config).
    #[arg(long, conflicts_with = "config")]
    socket: Option<PathBuf>,
    /// The runtime directory holding the socket (default: `supervisor.runtime_dir`, then
    /// `$XDG_RUNTIME_DIR/glide`, `/run/glide`, a per-user temp directory).
    #[arg(long)]
    runtime_dir: Option<PathBuf>,
}

impl Target {
    /// The socket path, or the config error (exit 2).
    pub(crate) fn socket(&self) -> Result<PathBuf, ConfigError> {
        if let Some(s) = &self.socket {
            return Ok(s.clone());
        }
        let file = self.config.as_ref().expect("clap requires --config without --socket");
        let cfg = VehicleConfig::load(file)?;
        Ok(socket_of(&cfg, self.runtime_dir.clone()))
    }

    /// Send `req`; print errors; exit 1 when refused or unreachable, 2 on a config error.
    pub(crate) fn ask(&self, req: &Request) -> Result<Response, ExitCode> {
        let socket = self.socket().map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(ConfigError::EXIT_CODE)
        })?;
        match control::request(&socket, req, TIMEOUT) {
            Ok(r) if r.ok => Ok(r),
            Ok(r) => {
                eprintln!("error: {}", r.error.unwrap_or_else(|| "refused".into()));
                Err(ExitCode::FAILURE)
            }
            Err(e) => {
                eprintln!("error: {e}");
                Err(ExitCode::FAILURE)
            }
        }
    }
}

/// The control socket of `cfg`'s vehicle (`runtime_dir` overriding the config's).
pub(crate) fn socket_of(cfg: &VehicleConfig, runtime_dir: Option<PathBuf>) -> PathBuf {
    let dir = runtime_dir.or_else(|| cfg.supervisor.runtime_dir.clone());
    control::socket_path(dir.as_deref(), &cfg.fleet.name, &cfg.vehicle.name)
}

/// Arguments of `glide status`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    target: Target,
    /// One JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub(crate) fn main(args: Args) -> ExitCode {
    let response = match args.target.ask(&Request::Status) {
        Ok(r) => r,
        Err(code) => return code,
    };
    let Some(status) = response.status else {
        eprintln!("error: the vehicle answered without a status");
        return ExitCode::FAILURE;
    };
    if args.json {
        match serde_json::to_string(&status) {
            Ok(line) => println!("{line}"),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    } else {
        print!("{}", table(&status));
    }
    ExitCode::SUCCESS
}

/// The human-readable report: one line per actor, then the alarms, then each panel's
/// fields (the link's: `peers.<name>.connected`, `outbox.<peer>/<stream>.depth`, …). `DEPTH` is the mailbox
/// depth; `COUNTERS` the actor's published counters as `name=value`, by name.
fn table(s: &TreeStatus) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(out, "{}: {}", s.tree, s.mode);
    let w = s.actors.iter().map(|a| a.path.len()).max().unwrap_or(4).max(4);
    let counters: Vec<String> = s.actors.iter().map(|a| counters_cell(&a.counters)).collect();
    let cw = counters.iter().map(String::len).max().unwrap_or(0).max("COUNTERS".len());
    let _ = writeln!(
        out,
        "{:w$}  {:16}  {:10}  {:>4}  {:>8}  {:>5}  {:>5}  {:>9}  {:cw$}  LAST FAILURE",
        "PATH", "KIND", "STATE", "INC", "RESTARTS", "LOST", "DEPTH", "UPTIME_S", "COUNTERS"
    );
    for (a, counters) in s.actors.iter().zip(&counters) {
        let failure = a.last_failure.as_ref().map(|f| f.cause.as_str()).unwrap_or("-");
        // A process child shows the process it runs in: `process 4711`.
        let kind = match a.os_pid {
            Some(pid) => format!("{} {pid}", a.kind),
            None => a.kind.clone(),
        };
        let _ = writeln!(
            out,
            "{:w$}  {:16}  {:10}  {:>4}  {:>8}  {:>5}  {:>5}  {:>9.1}  {:cw$}  {}",
            a.path,
            kind,
            a.state.as_str(),
            a.incarnation,
            a.restarts,
            a.lost_messages,
            a.mailbox_depth,
            a.uptime_s,
            counters,
            failure
        );
    }
    if s.alarms.is_empty() {
        let _ = writeln!(out, "alarms: none");
    } else {
        let _ = writeln!(out, "alarms:");
        for al in &s.alarms {
            let _ = writeln!(out, "  {:?} {}: {}", al.severity, al.key, al.message);
        }
    }
    for (key, doc) in &s.panels {
        let _ = writeln!(out, "{key}:");
        fields(&mut out, "", doc);
    }
    out
}

/// A panel's fields, one `  path: value` line each (nested objects as `a.b`; absent
/// values as `-`).
fn fields(out: &mut String, prefix: &str, v: &serde_json::Value) {
    use std::fmt::Write;
    match v {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                fields(out, &path, v);
            }
        }
        serde_json::Value::Null => {
            let _ = writeln!(out, "  {prefix}: -");
        }
        serde_json::Value::String(text) => {
            let _ = writeln!(out, "  {prefix}: {text}");
        }
        other => {
            let _ = writeln!(out, "  {prefix}: {other}");
        }
    }
}

/// `name=value` pairs separated by commas (`-` when the actor publishes none).
fn counters_cell(counters: &std::collections::BTreeMap<String, u64>) -> String {
    if counters.is_empty() {
        return "-".to_string();
    }
    counters.iter().map(|(name, value)| format!("{name}={value}")).collect::<Vec<_>>().join(",")
}

#[cfg(test)]
mod tests {
    use glide_runtime::supervisor::{ActorStatus, ChildState, Failure};

    use super::*;

    fn actor(path: &str, depth: u64, counters: &[(&str, u64)]) -> ActorStatus {
        ActorStatus {
            path: path.into(),
            kind: "actor".into(),
            restart: "permanent".into(),
            state: ChildState::Running,
            incarnation: 1,
            restarts: 0,
            lost_messages: 0,
            refused_messages: 0,
            mailbox_depth: depth,
            counters: counters.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            last_failure: None,
            os_pid: None,
            uptime_s: 12.0,
        }
    }

    fn columns(line: &str) -> Vec<&str> {
        line.split_whitespace().collect()
    }

    #[test]
    fn status_table_shows_depth_and_counters() {
        let mut failed = actor("ugv/tracking", 0, &[]);
        failed.restarts = 1;
        failed.incarnation = 2;
        failed.last_failure = Some(Failure::now("probe told to panic"));
        let s = TreeStatus {
            tree: "ugv".into(),
            mode: "running".into(),
            actors: vec![
                actor("ugv/ordering", 3, &[("recomputations", 3), ("legs", 12)]),
                actor("ugv/planner", 0, &[]),
                failed,
            ],
            alarms: vec![],
            panels: [(
                "autopilot".to_string(),
                serde_json::json!({"connected": true, "attitude_deg": {"roll": 1.5}, "battery": null, "mode": "OFFBOARD"}),
            )]
            .into(),
        };
        let text = table(&s);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "ugv: running");
        assert_eq!(
            columns(lines[1]),
            ["PATH", "KIND", "STATE", "INC", "RESTARTS", "LOST", "DEPTH", "UPTIME_S", "COUNTERS", "LAST", "FAILURE"]
        );
        assert_eq!(
            columns(lines[2]),
            ["ugv/ordering", "actor", "running", "1", "0", "0", "3", "12.0", "legs=12,recomputations=3", "-"]
        );
        assert_eq!(columns(lines[3]), ["ugv/planner", "actor", "running", "1", "0", "0", "0", "12.0", "-", "-"]);
        assert!(lines[4].ends_with("  -                         probe told to panic"), "{}", lines[4]);
        // The columns line up: every row starts its counters where the header does.
        let at = lines[1].find("COUNTERS").unwrap();
        assert_eq!(lines[2].find("legs=12").unwrap(), at);
        assert_eq!(&lines[3][at..at + 2], "- ");
        assert_eq!(lines[5], "alarms: none");
        assert_eq!(
            lines[6..],
            ["autopilot:", "  attitude_deg.roll: 1.5", "  battery: -", "  connected: true", "  mode: OFFBOARD"]
        );
    }

    #[test]
    fn the_link_panel_shows_peers_outbox_and_counts_by_reason() {
        use glide_link::shell::report::{LinkReport, OutboxReport, PeerReport};
        let peer = PeerReport {
            id: 2,
            connected: true,
            since_unix_us: Some(1_700_000_000_000_000),
            connected_for_s: Some(12.5),
            last_heard_s: Some(0.1),
            tx_bytes_per_s: 80.0,
            rx_bytes_per_s: 1200.0,
            tx_bytes: 800,
            rx_bytes: 12000,
        };
        let report = LinkReport {
            transport: "zenoh".into(),
            epoch: 1_700_000_000,
            peers: [("uav-search".to_string(), peer)].into(),
            outbox: [("uav-search/heartbeat".to_string(), OutboxReport { depth: 1, oldest_unacked_s: 0.2 })].into(),
            outbox_bytes: 120,
            quota_bytes: 1 << 26,
            store_commits: 12,
            store_writes: 40,
            replay_messages: 3,
            queued: 9,
            sent: 9,
            resent: 2,
            control_sent: 30,
            frames_received: 50,
            acknowledged: 8,
            delivered: 40,
            expired_unsent: 0,
            refused_quota_full: 0,
            dropped_at_input: 0,
            rejected: [("duplicate".to_string(), 4), ("unauthenticated".to_string(), 1)].into(),
            rejected_by_peers: Default::default(),
        };
        let s = TreeStatus {
            tree: "ugv".into(),
            mode: "running".into(),
            actors: vec![],
            alarms: vec![],
            panels: [("link".to_string(), serde_json::to_value(&report).unwrap())].into(),
        };
        let text = table(&s);
        for line in [
            "link:",
            "  peers.uav-search.connected: true",
            "  peers.uav-search.connected_for_s: 12.5",
            "  peers.uav-search.rx_bytes_per_s: 1200.0",
            "  outbox.uav-search/heartbeat.depth: 1",
            "  outbox.uav-search/heartbeat.oldest_unacked_s: 0.2",
            "  delivered: 40",
            "  resent: 2",
            "  rejected.duplicate: 4",
            "  rejected.unauthenticated: 1",
        ] {
            assert!(text.lines().any(|l| l == line), "`{line}` missing from:\n{text}");
        }
    }
}
