//! The control channel's wire format: one JSON object per line, one request per
//! connection. Requests come from outside the process, so [`parse_request`] bounds and
//! validates everything (it is fuzzed: `fuzz/fuzz_targets/control_request.rs`).

use serde::{Deserialize, Serialize};

use crate::supervisor::TreeStatus;

/// Longest request line accepted, bytes (newline excluded).
pub const MAX_REQUEST_BYTES: usize = 4096;
/// Longest actor path accepted, bytes.
pub const MAX_PATH_BYTES: usize = 256;

/// What an operator tool asks a running `glide` process.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum Request {
    /// Every actor's status and the alarms.
    Status,
    /// Fault injection: the actor fails as a panic would.
    Kill {
        /// Path (`ugv/planner`) or unique name (`planner`).
        path: String,
    },
    /// Operator reset of a held safe state.
    Reset,
    /// The operator's hold: engage the safe state now.
    Hold,
    /// The safety driver's engage: a ground vehicle's drive-by-wire takes control of the
    /// vehicle (PACMOD's own checks still apply).
    Engage,
}

/// Why a request line was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RequestError {
    /// Longer than [`MAX_REQUEST_BYTES`].
    #[error("request longer than {MAX_REQUEST_BYTES} bytes")]
    TooLong,
    /// Not UTF-8.
    #[error("request is not UTF-8")]
    NotUtf8,
    /// Not a known request object.
    #[error("malformed request: {0}")]
    Malformed(String),
    /// The actor path is empty, too long, or has characters other than a-z, A-Z, 0-9,
    /// '-', '_' and '/' separating non-empty segments.
    #[error("invalid actor path `{0}`")]
    InvalidPath(String),
}

fn valid_path(p: &str) -> bool {
    !p.is_empty()
        && p.len() <= MAX_PATH_BYTES
        && p.split('/')
            .all(|seg| !seg.is_empty() && seg.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_'))
}

/// Parse one request line (a trailing newline is allowed).
pub fn parse_request(line: &[u8]) -> Result<Request, RequestError> {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    if line.len() > MAX_REQUEST_BYTES {
        return Err(RequestError::TooLong);
    }
    let text = std::str::from_utf8(line).map_err(|_| RequestError::NotUtf8)?;
    // A flat shape first: serde's internally tagged enums let unknown keys through on
    // unit variants, and an operator typo must not pass silently.
    let raw: RawRequest = serde_json::from_str(text).map_err(|e| RequestError::Malformed(e.to_string()))?;
    match (raw.op.as_str(), raw.path) {
        ("status", None) => Ok(Request::Status),
        ("reset", None) => Ok(Request::Reset),
        ("hold", None) => Ok(Request::Hold),
        ("engage", None) => Ok(Request::Engage),
        ("kill", Some(path)) if valid_path(&path) => Ok(Request::Kill { path }),
        ("kill", Some(path)) => Err(RequestError::InvalidPath(path.chars().take(64).collect())),
        ("kill", None) => Err(RequestError::Malformed("`kill` needs a `path`".into())),
        ("status" | "reset" | "hold" | "engage", Some(_)) => {
            Err(RequestError::Malformed(format!("`{}` takes no `path`", raw.op)))
        }
        (op, _) => Err(RequestError::Malformed(format!("unknown op `{}`", op.chars().take(32).collect::<String>()))),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
    op: String,
    #[serde(default)]
    path: Option<String>,
}

/// The answer to a request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Response {
    /// Whether the request was carried out.
    pub ok: bool,
    /// For `status`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<TreeStatus>,
    /// Why not, when `ok` is false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Response {
    /// Done, nothing to report.
    pub fn done() -> Self {
        Self { ok: true, status: None, error: None }
    }

    /// The status report.
    pub fn status(status: TreeStatus) -> Self {
        Self { ok: true, status: Some(status), error: None }
    }

    /// Refused, with the reason.
    pub fn refused(error: impl Into<String>) -> Self {
        Self { ok: false, status: None, error: Some(error.into()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_every_request() {
        assert_eq!(parse_request(br#"{"op":"status"}"#), Ok(Request::Status));
        assert_eq!(parse_request(br#"{"op":"engage"}"#), Ok(Request::Engage));
        assert_eq!(parse_request(b"{\"op\":\"reset\"}\n"), Ok(Request::Reset));
        assert_eq!(parse_request(b"{\"op\":\"hold\"}"), Ok(Request::Hold));
        assert_eq!(
            parse_request(br#"{"op":"kill","path":"ugv/nav/planner"}"#),
            Ok(Request::Kill { path: "ugv/nav/planner".into() })
        );
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(parse_request(br#"{"op":"status","x":1}"#), Err(RequestError::Malformed(_))));
        assert!(matches!(parse_request(br#"{"op":"engage","path":"ugv"}"#), Err(RequestError::Malformed(_))));
        assert!(matches!(parse_request(br#"{"op":"format_disk"}"#), Err(RequestError::Malformed(_))));
        assert!(matches!(parse_request(b"\xff\xfe"), Err(RequestError::NotUtf8)));
        assert!(matches!(parse_request(br#"{"op":"kill","path":"a//b"}"#), Err(RequestError::InvalidPath(_))));
        assert!(matches!(parse_request(br#"{"op":"kill","path":"../etc"}"#), Err(RequestError::InvalidPath(_))));
        assert!(matches!(parse_request(br#"{"op":"kill","path":""}"#), Err(RequestError::InvalidPath(_))));
        let long = format!(r#"{{"op":"kill","path":"{}"}}"#, "a".repeat(MAX_REQUEST_BYTES));
        assert_eq!(parse_request(long.as_bytes()), Err(RequestError::TooLong));
    }

    #[test]
    fn response_round_trips() {
        let r = Response::refused("no actor `x`");
        let line = serde_json::to_string(&r).unwrap();
        assert_eq!(line, r#"{"ok":false,"error":"no actor `x`"}"#);
        assert_eq!(serde_json::from_str::<Response>(&line).unwrap(), r);
    }

    proptest! {
        #[test]
        fn never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
            let _ = parse_request(&bytes);
        }

        #[test]
        fn valid_kill_requests_round_trip(segs in proptest::collection::vec("[a-zA-Z0-9_-]{1,12}", 1..5)) {
            let req = Request::Kill { path: segs.join("/") };
            let line = serde_json::to_string(&req).unwrap();
            prop_assert_eq!(parse_request(line.as_bytes()), Ok(req));
        }
    }
}
