//! A restarted ground vehicle recovers its victims: a `glide run --simulate` UGV on the
//! Zenoh link is told three victims by a UAV's link in this test process, is killed with
//! SIGKILL, and comes back from its store with the three in its victim list (replayed to
//! its inbox from the link's journal, nothing resent by the UAV), then takes a fourth; and
//! a UGV killed while victims stream in (some delivered, not yet acknowledged) comes back
//! with every one of them, each once.

use std::path::Path;
use std::time::{Duration, Instant};

use glide_link::shell::{LinkConfig, LinkKind, ShellSetup, ZenohLink};
use glide_messages::wire::{Meta, ObjectClass, VictimDetection};
use glide_messages::{Point2, VehicleId, WireMessage};
use glide_runtime::config::FleetConfig;
use glide_runtime::link::Link;

mod support;
use support::{run_simulated, until, DEADLINE};

/// What the UGV logs when the fleet tells it of a new victim.
const REPORTED: &str = "victim reported by the fleet";

fn victim(n: u64) -> WireMessage {
    WireMessage::VictimDetection(VictimDetection {
        meta: Meta { source: VehicleId(2), boot_epoch: 1, seq: n, stamp_us: 0 },
        position: Point2::new(20.0 + 10.0 * n as f64, 30.0),
        uncertainty_m: 0.5,
        class: ObjectClass::Person,
        confidence: 0.9,
        hits: 3,
    })
}

/// Lines of `log` that report a victim.
fn reported(log: &Path) -> usize {
    std::fs::read_to_string(log).unwrap_or_default().lines().filter(|l| l.contains(REPORTED)).count()
}

fn wait_reported(log: &Path, n: usize) {
    let end = Instant::now() + DEADLINE;
    while reported(log) < n {
        assert!(Instant::now() < end, "{n} victims not reported within {DEADLINE:?}: {}", reported(log));
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn link_panel(config: &Path) -> serde_json::Value {
    until(config, "the link panel", |s| s["panels"]["link"].is_object())["panels"]["link"].clone()
}

/// A UGV config on the Zenoh link in `dir`, listening on a free port; the UAV's link to it.
async fn ugv_and_uav(dir: &Path) -> (std::path::PathBuf, ZenohLink) {
    let key = dir.join("fleet.key");
    glide_link::keygen(&key).unwrap();
    let port = support::free_port();
    let config = dir.join("ugv.toml");
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n[supervisor]\nruntime_dir = \"{}\"\n[link]\nkind = \"zenoh\"\nlisten = [\"tcp/127.0.0.1:{port}\"]\nkey_file = \"fleet.key\"\noutbox_dir = \"{}\"\n",
            dir.join("run").display(),
            dir.join("ugv-state").display(),
        ),
    )
    .unwrap();
    let uav_link = LinkConfig {
        kind: LinkKind::Zenoh,
        connect: vec![format!("tcp/127.0.0.1:{port}")],
        key_file: Some(key),
        outbox_dir: Some(dir.join("uav-state")),
        ..LinkConfig::default()
    };
    let setup = ShellSetup::from_config(&uav_link, &FleetConfig::default(), "uav-search").unwrap();
    (config, ZenohLink::start(setup).await.unwrap())
}

/// `text` without its terminal colour sequences (`ESC [ … m`).
fn plain(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            chars.by_ref().find(|c| *c == 'm');
        } else {
            out.push(c);
        }
    }
    out
}

/// The victims `log` reports, by number (their x position is 20 + 10 n).
fn reported_numbers(log: &Path) -> Vec<u64> {
    let text = plain(&std::fs::read_to_string(log).unwrap_or_default());
    text.lines()
        .filter(|l| l.contains(REPORTED))
        .filter_map(|l| l.split("x=").nth(1)?.split_whitespace().next()?.parse::<f64>().ok())
        .map(|x| ((x - 20.0) / 10.0).round() as u64)
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ground_vehicle_killed_mid_stream_comes_back_with_every_victim_once() {
    const N: u64 = 20;
    let dir = tempfile::tempdir().unwrap();
    let (config, uav) = ugv_and_uav(dir.path()).await;
    let first_log = dir.path().join("ugv-1.log");
    let ugv = run_simulated(&config, Some(&first_log), &[]);
    let sender = {
        let uav = uav.clone();
        tokio::spawn(async move {
            for n in 0..N {
                uav.send(victim(n)).unwrap();
                tokio::time::sleep(Duration::from_millis(40)).await;
            }
        })
    };
    tokio::task::block_in_place(|| wait_reported(&first_log, 5));
    drop(ugv);
    let second_log = dir.path().join("ugv-2.log");
    let ugv = run_simulated(&config, Some(&second_log), &[]);
    sender.await.unwrap();
    tokio::task::block_in_place(|| wait_reported(&second_log, N as usize));
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut got = reported_numbers(&second_log);
    got.sort_unstable();
    assert_eq!(got, (0..N).collect::<Vec<_>>(), "every victim, each once, after the restart");
    tokio::task::block_in_place(|| support::stop(ugv));
    uav.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_ground_vehicle_recovers_its_victims_from_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let (config, uav) = ugv_and_uav(dir.path()).await;
    let first_log = dir.path().join("ugv-1.log");
    let ugv = run_simulated(&config, Some(&first_log), &[]);
    for n in 0..3 {
        uav.send(victim(n)).unwrap();
    }
    tokio::task::block_in_place(|| wait_reported(&first_log, 3));
    let end = Instant::now() + DEADLINE;
    while !uav.report().outbox.is_empty() {
        assert!(Instant::now() < end, "the UGV never acknowledged: {:?}", uav.report());
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let resent_before = uav.report().resent;

    // SIGKILL: no orderly stop. The UGV comes back from its store.
    drop(ugv);
    let second_log = dir.path().join("ugv-2.log");
    let ugv = run_simulated(&config, Some(&second_log), &[]);
    tokio::task::block_in_place(|| wait_reported(&second_log, 3));
    let panel = tokio::task::block_in_place(|| link_panel(&config));
    assert_eq!(panel["replay_messages"], 3, "{panel}");
    assert_eq!(uav.report().resent, resent_before, "recovered from the UGV's own store, nothing resent");

    uav.send(victim(3)).unwrap();
    tokio::task::block_in_place(|| wait_reported(&second_log, 4));
    // A moment for anything applied twice to show.
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(reported(&second_log), 4, "each victim once");
    tokio::task::block_in_place(|| support::stop(ugv));
    uav.close().await;
}
