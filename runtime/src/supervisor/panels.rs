//! Structured state for `glide status`: each actor may publish named documents (the
//! autopilot's vehicle state, …), replaced whole on every publish, shown as fields in the
//! human status and as JSON objects in `glide status --json`.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};

use serde::Serialize;

/// The tree's published panels, by key (by convention the actor's name). Cheap to clone
/// (shared); get it from [`super::ChildContext::panels`] or [`super::SupervisionTree::panels`].
#[derive(Debug, Clone, Default)]
pub struct PanelBoard {
    inner: Arc<Mutex<BTreeMap<String, serde_json::Value>>>,
}

impl PanelBoard {
    /// An empty board.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, BTreeMap<String, serde_json::Value>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Publish `value` as the panel `key`, replacing what was there. A value that does not
    /// serialise (a map with non-string keys) is published as its error text.
    pub fn publish(&self, key: impl Into<String>, value: &impl Serialize) {
        let doc = serde_json::to_value(value).unwrap_or_else(|e| serde_json::Value::String(e.to_string()));
        self.lock().insert(key.into(), doc);
    }

    /// Remove the panel `key`; `true` if it was there.
    pub fn remove(&self, key: &str) -> bool {
        self.lock().remove(key).is_some()
    }

    /// Every panel, ordered by key.
    pub fn snapshot(&self) -> BTreeMap<String, serde_json::Value> {
        self.lock().clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Link {
        connected: bool,
        roll_deg: f64,
    }

    #[test]
    fn a_panel_is_replaced_whole_and_removed() {
        let board = PanelBoard::new();
        board.publish("autopilot", &Link { connected: false, roll_deg: 0.0 });
        board.publish("autopilot", &Link { connected: true, roll_deg: 5.5 });
        let snap = board.snapshot();
        assert_eq!(snap["autopilot"], serde_json::json!({"connected": true, "roll_deg": 5.5}));
        assert!(board.remove("autopilot") && !board.remove("autopilot"));
        assert!(board.snapshot().is_empty());
    }
}
