//! The soak: detections sent by a UAV process through a TCP proxy that cuts the link at
//! random moments, the UAV killed with SIGKILL now and then and restarted from its store;
//! the ground vehicle's link counts what it is delivered. A detection whose receipt had
//! resolved and that never arrives is lost; one delivered twice under the same identity is
//! duplicated. A detection the UAV made durable but died before hearing so is sent again
//! by the restarted UAV under a new identity (its application does not know it was
//! queued): counted apart, as `resent_by_restarted_sender`.

use std::collections::{BTreeSet, HashSet};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use glide_link::shell::ZenohLink;
use glide_runtime::link::Link;
use rand::{Rng, SeedableRng};
use tokio::sync::mpsc;

use super::proxy::Proxy;
use super::vehicles::{free_port, number, setup, tcp, victim, UAV, UGV};

/// The environment variable that makes this binary the soak's UAV process:
/// `<store dir>|<port>|<from>|<to>`.
pub(crate) const SENDER: &str = "GLIDE_LINK_BENCH_SENDER";

/// What the soak counted.
pub(crate) struct Soak {
    pub(crate) detections: u64,
    pub(crate) outages: u64,
    pub(crate) kills: u64,
    pub(crate) lost: u64,
    pub(crate) duplicated: u64,
    pub(crate) resent_by_restarted_sender: u64,
    pub(crate) wall_s: f64,
}

/// The UAV process: send `from..to`, one every 1 ms, print `durable N` as each is durable.
pub(crate) fn sender_main(spec: &str) {
    let parts: Vec<&str> = spec.split('|').collect();
    let (dir, port, from, to) =
        (parts[0], parts[1].parse().unwrap(), parts[2].parse().unwrap(), parts[3].parse().unwrap());
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    rt.block_on(async move {
        let uav = ZenohLink::start(setup("soak", UAV, UGV, vec![], vec![tcp(port)], Path::new(dir))).await.unwrap();
        let (tx, mut rx) = mpsc::unbounded_channel::<u64>();
        let printer = tokio::spawn(async move {
            while let Some(n) = rx.recv().await {
                println!("durable {n}");
            }
        });
        for n in from..to {
            let mut receipt = uav.send_with_receipt(victim(n)).unwrap();
            let tx = tx.clone();
            tokio::spawn(async move {
                if receipt.durable().await.is_ok() {
                    let _ = tx.send(n);
                }
            });
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        drop(tx);
        let _ = printer.await;
        println!("all durable");
        std::future::pending::<()>().await;
    });
}

struct Sender(Child);

impl Drop for Sender {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn_sender(dir: &Path, port: u16, from: u64, to: u64) -> (Sender, mpsc::UnboundedReceiver<String>) {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .env(SENDER, format!("{}|{port}|{from}|{to}", dir.display()))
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
    (Sender(child), rx)
}

/// `detections` through `outages` random cuts and `kills` sender kills (seeded).
pub(crate) async fn run(detections: u64, outages: u64, kills: u64, seed: u64) -> Soak {
    let started = std::time::Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = ZenohLink::start(setup("soak", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await.unwrap();
    let proxy = Proxy::start(port).await;
    let proxy_port = proxy.port;
    let mut sub = ugv.subscribe();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut cut_rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0xC0FFEE);
    let cutter = tokio::spawn(async move {
        for _ in 0..outages {
            tokio::time::sleep(Duration::from_millis(cut_rng.gen_range(50..250))).await;
            proxy.set_cut(true);
            tokio::time::sleep(Duration::from_millis(cut_rng.gen_range(20..250))).await;
            proxy.set_cut(false);
        }
        proxy
    });

    let mut durable: BTreeSet<u64> = BTreeSet::new();
    let (mut next, mut killed) = (0u64, 0u64);
    // The last UAV process, which lives until its backlog is delivered.
    let mut last = None;
    while next < detections {
        let (child, mut lines) = spawn_sender(dir.path(), proxy_port, next, detections);
        let kill_after = if killed < kills { rng.gen_range(200..1200) } else { u64::MAX };
        let mut seen = 0u64;
        let mut complete = false;
        while let Some(line) = tokio::time::timeout(Duration::from_secs(120), lines.recv()).await.unwrap() {
            if line == "all durable" {
                complete = true;
                break;
            }
            if let Some(n) = line.strip_prefix("durable ").and_then(|n| n.parse().ok()) {
                durable.insert(n);
                seen += 1;
                if seen >= kill_after {
                    break;
                }
            }
        }
        if complete {
            last = Some(child);
        } else {
            drop(child);
            killed += 1;
        }
        // The restarted UAV resumes after the last detection it heard was durable.
        next = durable.last().map_or(0, |n| n + 1);
        if complete {
            break;
        }
    }
    // The proxy stays up (uncut) until the last detection is in.
    let proxy = cutter.await.unwrap();

    let mut ids = HashSet::new();
    let mut got: Vec<u64> = Vec::new();
    let mut duplicated = 0;
    let want: BTreeSet<u64> = durable.clone();
    let mut have: BTreeSet<u64> = BTreeSet::new();
    while !want.is_subset(&have) {
        let Ok(Some(d)) = tokio::time::timeout(Duration::from_secs(60), sub.recv()).await else { break };
        let Some(n) = number(&d) else { continue };
        if !ids.insert((d.from, d.id)) {
            duplicated += 1;
        }
        got.push(n);
        have.insert(n);
    }
    // Whatever else was in flight.
    tokio::time::sleep(Duration::from_millis(500)).await;
    while let Some(d) = sub.try_recv() {
        if let Some(n) = number(&d) {
            if !ids.insert((d.from, d.id)) {
                duplicated += 1;
            }
            got.push(n);
        }
    }
    drop(last);
    drop(proxy);
    ugv.close().await;
    let lost = want.difference(&have).count() as u64;
    Soak {
        detections,
        outages,
        kills: killed,
        lost,
        duplicated,
        resent_by_restarted_sender: got.len() as u64 - duplicated - have.len() as u64,
        wall_s: started.elapsed().as_secs_f64(),
    }
}
