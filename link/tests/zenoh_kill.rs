//! A sender killed with SIGKILL mid-stream and restarted from its store loses nothing it
//! had reported durable, and the receiver applies nothing twice: the sender is this test
//! binary run again as a child process (the ignored `child_sender`), the receiver a
//! Zenoh link in the test process.

#![cfg(feature = "shell")]

mod shell_support;
mod support;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use glide_messages::VehicleId;
use glide_runtime::link::Link;
use tokio::sync::mpsc;

use shell_support::*;
use support::messages;

const DIR: &str = "GLIDE_LINK_TEST_DIR";
const PORT: &str = "GLIDE_LINK_TEST_PORT";
const RANGE: &str = "GLIDE_LINK_TEST_RANGE";

/// Run only as the child of `a_sender_killed_mid_stream_loses_nothing_it_made_durable`:
/// sends victims `from..to`, one every 3 ms, printing `durable N` once each is durable,
/// then `all durable`, then waits to be killed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "the child process of a_sender_killed_mid_stream_loses_nothing_it_made_durable"]
async fn child_sender() {
    let dir = std::env::var(DIR).unwrap();
    let port: u16 = std::env::var(PORT).unwrap().parse().unwrap();
    let range = std::env::var(RANGE).unwrap();
    let (from, to) = range.split_once("..").unwrap();
    let (from, to): (u64, u64) = (from.parse().unwrap(), to.parse().unwrap());
    let uav = start(setup("kill", UAV, UGV, vec![], vec![tcp(port)], Path::new(&dir))).await;
    for n in from..to {
        let mut receipt = uav.send_with_receipt(messages::victim(VehicleId(UAV.0), n)).unwrap();
        receipt.durable().await.unwrap();
        println!("durable {n}");
        tokio::time::sleep(Duration::from_millis(3)).await;
    }
    println!("all durable");
    std::future::pending::<()>().await;
}

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Start the sender child for `range`; its stdout lines arrive on the returned channel.
fn sender(dir: &Path, port: u16, range: &str) -> (Killed, mpsc::UnboundedReceiver<String>) {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "child_sender", "--nocapture", "--test-threads=1"])
        .env(DIR, dir)
        .env(PORT, port.to_string())
        .env(RANGE, range)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::unbounded_channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (Killed(child), rx)
}

/// The numbers of the `durable N` lines until `stop` says enough (or `all durable`).
async fn durable_lines(lines: &mut mpsc::UnboundedReceiver<String>, stop: impl Fn(usize) -> bool) -> Vec<u64> {
    let mut durable = Vec::new();
    let end = tokio::time::Instant::now() + DEADLINE;
    while !stop(durable.len()) {
        let line = tokio::time::timeout_at(end, lines.recv()).await.expect("deadline passed").expect("child ended");
        // libtest's `test child_sender ... ` may open the first line.
        if line.ends_with("all durable") {
            break;
        }
        if let Some((_, n)) = line.rsplit_once("durable ") {
            durable.push(n.parse().unwrap());
        }
    }
    durable
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sender_killed_mid_stream_loses_nothing_it_made_durable() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("kill", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let mut sub = ugv.subscribe();

    // 300 victims, the sender killed once 120 are durable (the rest never sent).
    let (child, mut lines) = sender(dir.path(), port, "0..300");
    let first = durable_lines(&mut lines, |n| n >= 120).await;
    drop(child);
    // Restarted from its store, it sends 300..350 in a new boot.
    let (child, mut lines) = sender(dir.path(), port, "300..350");
    let second = durable_lines(&mut lines, |_| false).await;
    assert_eq!(second, (300..350).collect::<Vec<_>>());

    let mut got = Vec::new();
    receive_until(&mut sub, &mut got, |g| victim_numbers(g).last() == Some(&349)).await;
    drop(child);
    let numbers = victim_numbers(&got);
    assert!(numbers.windows(2).all(|w| w[0] < w[1]), "in order, none twice: {numbers:?}");
    for n in first.iter().chain(&second) {
        assert!(numbers.contains(n), "victim {n} was durable and is lost: {numbers:?}");
    }
    assert!(numbers.iter().all(|n| *n < 350));
    let epochs: std::collections::BTreeSet<u32> = got.iter().filter_map(|d| d.id.map(|i| i.epoch)).collect();
    assert_eq!(epochs.len(), 2, "two boots of the sender");
    ugv.close().await;
}
