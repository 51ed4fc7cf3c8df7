//! Readiness: what the vehicle still waits for before it reports ready (systemd's
//! `READY=1`, the operator's log line). An actor that needs time to become useful (a
//! detector building its TensorRT engine) holds a named condition and releases it when done.

use std::collections::BTreeSet;
use std::sync::Arc;

use tokio::sync::watch;

/// The vehicle's pending readiness conditions. Cheap to clone (shared).
#[derive(Debug, Clone)]
pub struct Readiness {
    pending: Arc<watch::Sender<BTreeSet<String>>>,
}

impl Default for Readiness {
    fn default() -> Self {
        Self { pending: Arc::new(watch::channel(BTreeSet::new()).0) }
    }
}

impl Readiness {
    /// Nothing pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// The vehicle is not ready until `what` is released.
    pub fn hold(&self, what: &str) {
        self.pending.send_modify(|p| {
            p.insert(what.to_owned());
        });
    }

    /// `what` is ready (again).
    pub fn release(&self, what: &str) {
        self.pending.send_if_modified(|p| p.remove(what));
    }

    /// What is still pending, in name order.
    pub fn pending(&self) -> Vec<String> {
        self.pending.borrow().iter().cloned().collect()
    }

    /// Wait until nothing is pending.
    pub async fn wait(&self) {
        let mut rx = self.pending.subscribe();
        // The sender lives as long as `self`: the wait cannot fail.
        let _ = rx.wait_for(BTreeSet::is_empty).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn waits_for_every_condition() {
        let r = Readiness::new();
        r.wait().await;
        r.hold("detection");
        r.hold("camera");
        assert_eq!(r.pending(), ["camera", "detection"]);
        let waiter = tokio::spawn({
            let r = r.clone();
            async move { r.wait().await }
        });
        r.release("camera");
        tokio::task::yield_now().await;
        assert!(!waiter.is_finished());
        r.release("detection");
        waiter.await.unwrap();
        assert!(r.pending().is_empty());
    }
}
