//! The inter-vehicle link under load, on loopback, in one run:
//!
//! * **soak**: 10 000 detections from a UAV process through a TCP proxy that cuts the link
//!   100 times at random moments, the UAV killed with SIGKILL 10 times and restarted from
//!   its store: lost (durable at the sender, never delivered) and duplicated (delivered
//!   twice under one identity) — both must be 0;
//! * **healthy**: delivery latency p50 / p99 (send → the receiver's subscriber) beside the
//!   same run's commit latency (send → the receipt: the store's group commit, durable);
//! * **backlog**: the time to flush 10 000 detections queued during an outage;
//! * **bytes per detection** on the wire (payload, tag, header and their share of the
//!   acknowledgements), healthy (one at a time) and in the backlog;
//! * **baseline**: plain Zenoh put / subscribe of the same messages without the outbox,
//!   so the cost of durability is a ratio.
//!
//! Targets: delivery p99 ≤ 2 × commit p99 + 1 ms; backlog flushed in ≤ 2 s; ≤ 200 bytes
//! per detection. Writes `bench/results/link.json`.

#[path = "link/backlog.rs"]
mod backlog;
#[path = "link/healthy.rs"]
mod healthy;
#[path = "link/plain.rs"]
mod plain;
#[path = "link/proxy.rs"]
mod proxy;
#[path = "link/soak.rs"]
mod soak;
#[path = "link/vehicles.rs"]
mod vehicles;

use std::time::Duration;

use glide_bench::{print_summary, round3};

const DETECTIONS: u64 = 10_000;
const OUTAGES: u64 = 100;
const KILLS: u64 = 10;
const LATENCY_SAMPLES: u64 = 2_000;
const WARMUP: u64 = 100;
const PACE: Duration = Duration::from_millis(2);

fn main() {
    if let Ok(spec) = std::env::var(soak::SENDER) {
        soak::sender_main(&spec);
        return;
    }
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let (soak, healthy, backlog, plain) = rt.block_on(async {
        let soak = soak::run(DETECTIONS, OUTAGES, KILLS, 0x5eed).await;
        let healthy = healthy::run(LATENCY_SAMPLES, WARMUP, PACE).await;
        let backlog = backlog::run(DETECTIONS).await;
        let plain = plain::run(LATENCY_SAMPLES, WARMUP, PACE).await;
        (soak, healthy, backlog, plain)
    });
    let (p50, p99) = (healthy.delivery.quantile_us(0.5), healthy.delivery.quantile_us(0.99));
    let commit_p99 = healthy.commit.quantile_us(0.99);
    let plain_p99 = plain.quantile_us(0.99);
    let latency_target_us = 2.0 * commit_p99 + 1000.0;
    print_summary(
        "link",
        serde_json::json!({
            "soak": {
                "detections": soak.detections,
                "outages": soak.outages,
                "sender_kills": soak.kills,
                "lost": soak.lost,
                "duplicated": soak.duplicated,
                "resent_by_restarted_sender": soak.resent_by_restarted_sender,
                "wall_s": round3(soak.wall_s),
            },
            "healthy": {
                "delivery": healthy.delivery.summary(),
                "commit": healthy.commit.summary(),
                "pace_ms": PACE.as_millis() as u64,
            },
            "plain_zenoh": plain.summary(),
            "backlog": {
                "detections": DETECTIONS,
                "flush_s": round3(backlog.flush_s),
                "from_restore_s": round3(backlog.from_restore_s),
                "delivered": backlog.delivered,
                "out_of_order": backlog.disordered,
            },
            "bytes_per_detection": {
                "healthy": round3(healthy.bytes_per_detection),
                "backlog": round3(backlog.bytes_per_detection),
            },
            "ratios": {
                "delivery_p99_over_plain_p99": round3(p99 / plain_p99.max(1e-9)),
                "delivery_p50_over_plain_p50": round3(p50 / plain.quantile_us(0.5).max(1e-9)),
            },
            "targets": {
                "lost_and_duplicated_zero": soak.lost == 0 && soak.duplicated == 0,
                "delivery_p99_us": round3(p99),
                "delivery_p99_limit_us": round3(latency_target_us),
                "delivery_p99_within": p99 <= latency_target_us,
                "backlog_flush_within_2s": backlog.flush_s <= 2.0,
                "bytes_per_detection_within_200": healthy.bytes_per_detection <= 200.0 && backlog.bytes_per_detection <= 200.0,
            },
        }),
    );
}
