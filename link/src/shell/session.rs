//! The Zenoh session a vehicle's link runs on: a peer, configured explicitly.
//!
//! Multicast scouting and gossip are off (peers are the configured endpoints, nothing is
//! discovered), the link lease is short so that a dead peer's transport closes within
//! about a second, lost connections are retried every 250 ms up to 1 s, and opening the
//! session does not wait for any peer (the outbox holds what is sent meanwhile). The data
//! priority's transmit queue holds 16 batches (Zenoh's most), so that a burst of resends
//! is queued rather than dropped.

use zenoh::{Config, Session};

use super::error::ShellError;

/// What the session is built from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionSetup {
    /// Endpoints to listen on (`tcp/<address>:<port>`).
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// The link lease, milliseconds.
    pub lease_ms: u64,
}

/// Zenoh's config for `setup`.
pub fn zenoh_config(setup: &SessionSetup) -> Result<Config, ShellError> {
    let mut config = Config::default();
    let entries: [(&str, String); 13] = [
        ("mode", json("peer")),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        ("listen/endpoints", json(&setup.listen)),
        ("connect/endpoints", json(&setup.connect)),
        // Keep retrying peers that are not up yet, and those whose connection was lost.
        ("connect/timeout_ms", "-1".into()),
        ("connect/exit_on_failure", "false".into()),
        ("connect/retry", "{period_init_ms: 250, period_max_ms: 1000, period_increase_factor: 2}".into()),
        ("open/return_conditions/connect_scouted", "false".into()),
        ("open/return_conditions/declares", "false".into()),
        ("transport/link/tx/lease", setup.lease_ms.to_string()),
        ("transport/link/tx/keep_alive", "4".into()),
        // Frames are batched (not `express`): a window's burst of small frames shares one
        // batch instead of overflowing the queue, whose batches `Drop` would discard.
        ("transport/link/tx/queue/size/data", "16".into()),
    ];
    for (key, value) in entries {
        config.insert_json5(key, &value).map_err(|e| ShellError::Config(format!("{key}: {e}")))?;
    }
    Ok(config)
}

/// Open the session for `setup`.
pub async fn open(setup: &SessionSetup) -> Result<Session, ShellError> {
    let config = zenoh_config(setup)?;
    zenoh::open(config).await.map_err(|e| ShellError::Session(e.to_string()))
}

/// A value written as JSON5 (JSON is JSON5).
fn json<T: serde::Serialize + ?Sized>(value: &T) -> String {
    serde_json::to_string(value).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_is_a_peer_with_no_discovery_and_a_short_lease() {
        let setup = SessionSetup {
            listen: vec!["tcp/127.0.0.1:7447".into()],
            connect: vec!["tcp/127.0.0.1:7448".into()],
            lease_ms: 1000,
        };
        let config = zenoh_config(&setup).unwrap();
        let get = |key| config.get_json(key).unwrap();
        assert_eq!(get("mode"), "\"peer\"");
        assert_eq!(get("scouting/multicast/enabled"), "false");
        assert_eq!(get("scouting/gossip/enabled"), "false");
        assert_eq!(get("transport/link/tx/lease"), "1000");
        assert!(get("listen/endpoints").contains("tcp/127.0.0.1:7447"));
        assert!(get("connect/endpoints").contains("tcp/127.0.0.1:7448"));
    }
}
