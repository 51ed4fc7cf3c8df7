//! A backlog after an outage: the link cut, 10 000 detections made durable behind it, the
//! link restored; how long until the last is delivered (from the first delivery, and from
//! the restore, which adds Zenoh's reconnection), and the bytes per detection both
//! directions put on the wire meanwhile (acknowledgements shared across the backlog).

use std::time::{Duration, Instant};

use glide_link::shell::ZenohLink;
use glide_runtime::link::Link;

use super::healthy::{wait_drained, wire_bytes};
use super::proxy::Proxy;
use super::vehicles::{free_port, number, setup, tcp, victim, UAV, UGV};

/// What the backlog run measured.
pub(crate) struct Backlog {
    /// First delivery after the restore → last delivery, seconds.
    pub(crate) flush_s: f64,
    /// Restore → last delivery, seconds.
    pub(crate) from_restore_s: f64,
    /// Bytes on the wire, both directions, per detection, from the restore on.
    pub(crate) bytes_per_detection: f64,
    /// Detections delivered, and how many of them out of order or twice.
    pub(crate) delivered: u64,
    pub(crate) disordered: u64,
}

pub(crate) async fn run(n: u64) -> Backlog {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = ZenohLink::start(setup("backlog", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await.unwrap();
    let proxy = Proxy::start(port).await;
    let uav = ZenohLink::start(setup("backlog", UAV, UGV, vec![], vec![tcp(proxy.port)], dir.path())).await.unwrap();
    let mut sub = ugv.subscribe();
    // Connected first (one detection across), then cut.
    uav.send(victim(u64::MAX >> 12)).unwrap();
    tokio::time::timeout(Duration::from_secs(60), sub.recv()).await.unwrap().unwrap();
    wait_drained(&uav).await;
    proxy.set_cut(true);
    let mut receipts = Vec::with_capacity(n as usize);
    for k in 0..n {
        receipts.push(uav.send_with_receipt(victim(k)).unwrap());
    }
    for mut r in receipts {
        r.durable().await.unwrap();
    }
    // Let the peer be declared gone (its silence limit), as after a real outage.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let before = wire_bytes(&uav, &ugv);
    let restored = Instant::now();
    proxy.set_cut(false);
    let (mut first, mut last, mut delivered, mut disordered, mut next) = (None, restored, 0u64, 0u64, 0u64);
    while delivered < n {
        let d = tokio::time::timeout(Duration::from_secs(120), sub.recv()).await.unwrap().unwrap();
        let Some(k) = number(&d) else { continue };
        let now = Instant::now();
        first.get_or_insert(now);
        last = now;
        delivered += 1;
        if k != next {
            disordered += 1;
        }
        next = k + 1;
    }
    wait_drained(&uav).await;
    let bytes = wire_bytes(&uav, &ugv) - before;
    uav.close().await;
    ugv.close().await;
    Backlog {
        flush_s: (last - first.unwrap_or(last)).as_secs_f64(),
        from_restore_s: (last - restored).as_secs_f64(),
        bytes_per_detection: bytes as f64 / n as f64,
        delivered,
        disordered,
    }
}
