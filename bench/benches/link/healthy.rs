//! A healthy loopback link: each detection's delivery latency (from `send` to the
//! receiver's subscriber) beside the same run's commit latency (from `send` to its
//! receipt: the store's group commit with `Durability::Immediate`), and the bytes both
//! directions put on the wire per detection.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glide_bench::Samples;
use glide_link::shell::ZenohLink;
use glide_runtime::link::Link;
use tokio::sync::mpsc;

use super::vehicles::{free_port, number, setup, tcp, victim, UAV, UGV};

/// What the healthy run measured.
pub(crate) struct Healthy {
    /// `send` → delivered at the receiver.
    pub(crate) delivery: Samples,
    /// `send` → receipt resolved (durable at the sender).
    pub(crate) commit: Samples,
    /// Bytes on the wire, both directions, per detection.
    pub(crate) bytes_per_detection: f64,
}

/// `n` detections, one every `pace`, after `warmup` unmeasured ones.
pub(crate) async fn run(n: u64, warmup: u64, pace: Duration) -> Healthy {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = ZenohLink::start(setup("healthy", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await.unwrap();
    let uav = ZenohLink::start(setup("healthy", UAV, UGV, vec![], vec![tcp(port)], dir.path())).await.unwrap();
    let sent: Arc<Mutex<HashMap<u64, Instant>>> = Arc::default();
    let mut sub = ugv.subscribe();
    let (got_tx, mut got_rx) = mpsc::unbounded_channel();
    let stamps = sent.clone();
    let receiver = tokio::spawn(async move {
        while let Some(d) = sub.recv().await {
            let at = Instant::now();
            if let Some(k) = number(&d) {
                let t0 = stamps.lock().unwrap().get(&k).copied();
                if let Some(t0) = t0 {
                    let _ = got_tx.send((k, at - t0));
                }
            }
        }
    });
    let (commit_tx, mut commit_rx) = mpsc::unbounded_channel();
    let mut before = None;
    for k in 0..warmup + n {
        if k == warmup {
            // The warm-up's acknowledgements are in before the measured bytes start.
            wait_drained(&uav).await;
            before = Some(wire_bytes(&uav, &ugv));
        }
        let t0 = Instant::now();
        sent.lock().unwrap().insert(k, t0);
        let mut receipt = uav.send_with_receipt(victim(k)).unwrap();
        let tx = commit_tx.clone();
        tokio::spawn(async move {
            if receipt.durable().await.is_ok() {
                let _ = tx.send((k, t0.elapsed()));
            }
        });
        tokio::time::sleep(pace).await;
    }
    drop(commit_tx);
    let mut delivery = Samples::with_capacity(n as usize);
    let mut seen = 0;
    while seen < warmup + n {
        let (k, latency) = tokio::time::timeout(Duration::from_secs(60), got_rx.recv()).await.unwrap().unwrap();
        seen += 1;
        if k >= warmup {
            delivery.push(latency);
        }
    }
    let mut commit = Samples::with_capacity(n as usize);
    while let Some((k, latency)) = commit_rx.recv().await {
        if k >= warmup {
            commit.push(latency);
        }
    }
    wait_drained(&uav).await;
    let bytes = wire_bytes(&uav, &ugv) - before.unwrap_or(0);
    receiver.abort();
    uav.close().await;
    ugv.close().await;
    Healthy { delivery, commit, bytes_per_detection: bytes as f64 / n as f64 }
}

/// Every byte both sides put on the wire so far.
pub(crate) fn wire_bytes(a: &ZenohLink, b: &ZenohLink) -> u64 {
    [a, b].iter().map(|l| l.report().peers.values().map(|p| p.tx_bytes).sum::<u64>()).sum()
}

/// Until the sender's outbox is empty (everything acknowledged).
pub(crate) async fn wait_drained(uav: &ZenohLink) {
    let end = Instant::now() + Duration::from_secs(120);
    while !uav.report().outbox.is_empty() {
        assert!(Instant::now() < end, "the outbox never drained: {:?}", uav.report().outbox);
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}
