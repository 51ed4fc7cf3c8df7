//! `[link]`: which link a vehicle uses, and how the Zenoh link is set up.

use std::path::{Path, PathBuf};

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Which link carries the vehicle's messages to the fleet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinkKind {
    /// The in-process hub: this vehicle alone (tests, a vehicle run on its own).
    #[default]
    InProcess,
    /// A Zenoh peer session with the durable outbox and end-to-end sealing.
    Zenoh,
}

/// The `[link]` section of a vehicle's config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// `in-process` or `zenoh`.
    pub kind: LinkKind,
    /// Zenoh endpoints this vehicle listens on (`tcp/<address>:<port>`).
    pub listen: Vec<String>,
    /// Zenoh endpoints of the other vehicles to connect to (`tcp/<address>:<port>`);
    /// connections are retried until they succeed and after every loss.
    pub connect: Vec<String>,
    /// The folder of the durable outbox and receiver state (`<fleet>-<vehicle>.redb`),
    /// relative to the config file. Unset: [`default_data_dir`]. On the Jetsons: the NVMe
    /// drive, not the SD card.
    pub outbox_dir: Option<PathBuf>,
    /// Most bytes of sealed messages the outbox holds; past it `send` refuses never-drop
    /// messages (`QuotaFull`, a critical alarm).
    pub quota_bytes: u64,
    /// Most bytes of delivered never-drop messages kept to replay after a restart.
    pub journal_bytes: u64,
    /// The radio's bandwidth cap per peer, bytes per second (0: no cap); after a quiet
    /// spell up to one second's worth (at least 2 KiB, at most 1 MiB) may go at once.
    pub bandwidth_bytes_per_s: u64,
    /// The fleet key file (64 hex digits, mode 600), relative to the config file.
    pub key_file: Option<PathBuf>,
    /// The key id this vehicle seals with (the fleet's current key).
    pub key_id: u8,
    /// During a key rotation: the previous key's file, still accepted.
    pub previous_key_file: Option<PathBuf>,
    /// The previous key's id.
    pub previous_key_id: u8,
    /// Zenoh's link lease, milliseconds: a silent peer's transport is closed after it.
    pub lease_ms: u64,
    /// How long a scout task stays worth delivering, seconds (the sender's clock).
    pub scout_task_lifetime_s: f64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            kind: LinkKind::InProcess,
            listen: Vec::new(),
            connect: Vec::new(),
            outbox_dir: None,
            quota_bytes: 64 << 20,
            journal_bytes: 64 << 20,
            bandwidth_bytes_per_s: 0,
            key_file: None,
            key_id: 1,
            previous_key_file: None,
            previous_key_id: 0,
            lease_ms: 1000,
            scout_task_lifetime_s: 10.0,
        }
    }
}

/// Where the outbox goes when `outbox_dir` is unset: systemd's `$STATE_DIRECTORY` (the
/// unit's `StateDirectory=glide`), else `$XDG_STATE_HOME/glide`, else
/// `$HOME/.local/state/glide`, else `/var/lib/glide`.
pub fn default_data_dir() -> PathBuf {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(dir) = var("STATE_DIRECTORY") {
        // systemd may list several, separated by colons: the first is ours.
        let text = dir.to_string_lossy().into_owned();
        return PathBuf::from(text.split(':').next().unwrap_or(&text));
    }
    if let Some(dir) = var("XDG_STATE_HOME") {
        return dir.join("glide");
    }
    if let Some(home) = var("HOME") {
        return home.join(".local/state/glide");
    }
    PathBuf::from("/var/lib/glide")
}

impl LinkConfig {
    /// The same config with its relative paths resolved against `dir` (the config file's
    /// folder).
    pub fn resolved(mut self, dir: &Path) -> Self {
        let resolve = |p: &mut Option<PathBuf>| {
            if let Some(path) = p.as_mut() {
                if path.is_relative() {
                    *path = dir.join(&*path);
                }
            }
        };
        resolve(&mut self.outbox_dir);
        resolve(&mut self.key_file);
        resolve(&mut self.previous_key_file);
        self
    }

    /// The outbox database of `vehicle` in fleet `fleet`.
    pub fn outbox_path(&self, fleet: &str, vehicle: &str) -> PathBuf {
        self.outbox_dir.clone().unwrap_or_else(default_data_dir).join(format!("{fleet}-{vehicle}.redb"))
    }
}

/// Why an endpoint string is not one this build can use.
fn endpoint_problem(endpoint: &str) -> Option<String> {
    let Some(address) = endpoint.strip_prefix("tcp/") else {
        return Some(format!("`{endpoint}`: only TCP endpoints (`tcp/<address>:<port>`) are built in"));
    };
    let address = address.split('#').next().unwrap_or(address);
    match address.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => None,
        _ => Some(format!("`{endpoint}`: expected `tcp/<address>:<port>`")),
    }
}

impl Validate for LinkConfig {
    fn validate(&self, v: &mut Validator) {
        for (key, list) in [("listen", &self.listen), ("connect", &self.connect)] {
            for (i, endpoint) in list.iter().enumerate() {
                if let Some(why) = endpoint_problem(endpoint) {
                    v.fail(&format!("{key}[{i}]"), why);
                }
            }
        }
        v.check("quota_bytes", self.quota_bytes >= 64 << 10, "at least 65536 bytes (a few hundred messages)");
        v.range("lease_ms", self.lease_ms as f64, 200.0, 60_000.0);
        v.range("scout_task_lifetime_s", self.scout_task_lifetime_s, 0.1, 3600.0);
        v.check(
            "previous_key_id",
            self.previous_key_id != self.key_id || self.previous_key_file.is_none(),
            "the previous key needs an id of its own",
        );
        if self.kind == LinkKind::Zenoh {
            v.check(
                "key_file",
                self.key_file.is_some(),
                "the Zenoh link seals every message: name the fleet key file (`glide keygen --out FILE` makes one)",
            );
            v.check(
                "listen",
                !(self.listen.is_empty() && self.connect.is_empty()),
                "the Zenoh link needs an endpoint to listen on or to connect to",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(cfg: &LinkConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        cfg.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn the_default_is_the_in_process_hub_and_valid() {
        assert!(problems(&LinkConfig::default()).is_empty());
    }

    #[test]
    fn zenoh_needs_a_key_and_an_endpoint_and_only_tcp_is_taken() {
        let cfg = LinkConfig { kind: LinkKind::Zenoh, ..LinkConfig::default() };
        let keys: Vec<String> = problems(&cfg).into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["key_file", "listen"]);
        let cfg = LinkConfig {
            kind: LinkKind::Zenoh,
            key_file: Some("fleet.key".into()),
            listen: vec!["tcp/127.0.0.1:7447".into(), "udp/127.0.0.1:7447".into()],
            connect: vec!["tcp/[::1]:7448".into(), "tcp/host".into()],
            ..LinkConfig::default()
        };
        let got = problems(&cfg);
        let keys: Vec<&str> = got.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["listen[1]", "connect[1]"], "{got:?}");
        assert!(got[0].1.contains("only TCP"), "{}", got[0].1);
    }

    #[test]
    fn relative_paths_follow_the_config_file() {
        let cfg = LinkConfig {
            key_file: Some("fleet.key".into()),
            outbox_dir: Some("/data".into()),
            ..LinkConfig::default()
        }
        .resolved(Path::new("/etc/glide"));
        assert_eq!(cfg.key_file, Some(PathBuf::from("/etc/glide/fleet.key")));
        assert_eq!(cfg.outbox_path("glide", "ugv"), PathBuf::from("/data/glide-ugv.redb"));
    }
}
