//! Raw subscriptions: every sample's payload bytes on a key expression, handed to a
//! callback as they are — for data that is not the fleet's sealed frames, such as a ROS 2
//! stack's topics over rmw_zenoh (`<domain>/<topic>/<type>/<hash>`).
//!
//! [`RawSession`] is a session of its own (peer mode, no discovery, explicit endpoints, as
//! the link's), for another Zenoh network — a ROS stack's router on the host — that should
//! not see the fleet's traffic nor share its lease.
//!
//! The callback runs on Zenoh's threads: it must not block (queue the bytes and return).
//! Dropping the [`RawSubscriber`] undeclares it. Nothing is sealed or checked here: what
//! arrives is whatever any peer on that network put.

use zenoh::pubsub::Subscriber;
use zenoh::Session;

use super::error::ShellError;
use super::session::{self, SessionSetup};

/// One sample: where it was put and its bytes.
#[derive(Debug, Clone, Copy)]
pub struct RawSample<'a> {
    /// The key it was put on (concrete: a wildcard subscription sees the real chunk).
    pub key_expr: &'a str,
    /// Its payload.
    pub payload: &'a [u8],
}

/// A declared raw subscriber; undeclared on drop.
#[derive(Debug)]
pub struct RawSubscriber {
    _subscriber: Subscriber<()>,
    key_expr: String,
}

impl RawSubscriber {
    /// What it subscribes to.
    pub fn key_expr(&self) -> &str {
        &self.key_expr
    }
}

/// A Zenoh session for raw subscriptions only, apart from the fleet link. Closed on drop
/// (once its subscribers are gone) or by [`RawSession::close`].
#[derive(Debug, Clone)]
pub struct RawSession {
    session: Session,
}

impl RawSession {
    /// Open a session for `setup` (the link's explicit configuration: peer, no scouting).
    pub async fn open(setup: &SessionSetup) -> Result<RawSession, ShellError> {
        Ok(RawSession { session: session::open(setup).await? })
    }

    /// Hand every sample put on `key_expr` (wildcards allowed) to `on_sample`.
    pub async fn subscribe_raw(
        &self,
        key_expr: &str,
        on_sample: impl Fn(RawSample<'_>) + Send + Sync + 'static,
    ) -> Result<RawSubscriber, ShellError> {
        let key = zenoh::key_expr::KeyExpr::try_from(key_expr.to_owned())
            .map_err(|e| ShellError::Session(format!("key expression `{key_expr}`: {e}")))?;
        let subscriber = self
            .session
            .declare_subscriber(key)
            .callback(move |sample| {
                let payload = sample.payload().to_bytes();
                on_sample(RawSample { key_expr: sample.key_expr().as_str(), payload: &payload });
            })
            .await
            .map_err(|e| ShellError::Session(format!("subscribing to `{key_expr}`: {e}")))?;
        Ok(RawSubscriber { _subscriber: subscriber, key_expr: key_expr.to_owned() })
    }

    /// Close the session (its subscribers receive nothing more).
    pub async fn close(self) {
        let _ = self.session.close().await;
    }
}
