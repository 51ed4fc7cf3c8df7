//! Two vehicles' Zenoh links on loopback in one test process: every kind of message
//! crosses; a TCP proxy between them cuts and restores the connection at random moments
//! while victims flow, and each arrives exactly once, in order; a restarted receiver is
//! replayed what it had acknowledged; a full quota refuses with `QuotaFull` and raises a
//! critical alarm; bytes and frames put on a vehicle's key from outside the fleet are
//! refused and counted, and nothing is delivered; a victim found behind an obstacle backlog
//! does not wait for it when the link returns.

#![cfg(feature = "shell")]

mod shell_support;
mod support;

use std::sync::atomic::Ordering;
use std::time::Duration;

use glide_link::shell::QUOTA_ALARM;
use glide_messages::{MessageKind, VehicleId, WireMessage};
use glide_runtime::link::{Link, LinkError};
use glide_runtime::supervisor::{AlarmBoard, PanelBoard, Severity};

use shell_support::proxy::Proxy;
use shell_support::*;
use support::{messages, rng};

fn uav_id() -> VehicleId {
    VehicleId(UAV.0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_kind_crosses_once_in_order_and_receipts_resolve() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("kinds", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let uav = start(setup("kinds", UAV, UGV, vec![], vec![tcp(port)], dir.path())).await;
    let mut at_ugv = ugv.subscribe();
    let mut at_uav = uav.subscribe();

    let mut sent = Vec::new();
    for n in 0..40 {
        let msg = if n % 4 == 3 { messages::obstacle(uav_id(), n) } else { messages::victim(uav_id(), n) };
        let mut receipt = uav.send_with_receipt(msg.clone()).unwrap();
        receipt.durable().await.unwrap();
        sent.push(msg);
    }
    uav.send(messages::heartbeat(uav_id(), 1)).unwrap();
    ugv.send(messages::vehicle_state(VehicleId(UGV.0), 7)).unwrap();

    let mut got = Vec::new();
    receive_until(&mut at_ugv, &mut got, |g| {
        g.iter().any(|d| d.message.kind() == MessageKind::Heartbeat) && g.len() > 40
    })
    .await;
    let never_drop: Vec<WireMessage> =
        got.iter().filter(|d| d.message.kind() != MessageKind::Heartbeat).map(|d| d.message.clone()).collect();
    let victims = |v: &[WireMessage]| -> Vec<WireMessage> {
        v.iter().filter(|m| m.kind() == MessageKind::VictimDetection).cloned().collect()
    };
    let obstacles = |v: &[WireMessage]| -> Vec<WireMessage> {
        v.iter().filter(|m| m.kind() == MessageKind::ObstacleReport).cloned().collect()
    };
    assert_eq!(victims(&never_drop), victims(&sent), "victims once each, in order");
    assert_eq!(obstacles(&never_drop), obstacles(&sent), "the map stream once each, in order");
    assert!(got.iter().all(|d| d.from == uav_id() && d.id.is_some()), "each with its identity");

    let mut back = Vec::new();
    receive_until(&mut at_uav, &mut back, |g| !g.is_empty()).await;
    assert_eq!(back[0].message, messages::vehicle_state(VehicleId(UGV.0), 7));

    // Everything is acknowledged; the operator view says so.
    wait_for("the outbox to drain", || uav.report().outbox.is_empty()).await;
    let report = uav.report();
    assert!(report.peers["ugv"].connected, "{report:?}");
    assert!(report.peers["ugv"].tx_bytes > 0);
    assert_eq!(report.acknowledged, 41);
    assert_eq!(ugv.report().delivered, 41);
    assert_eq!(ugv.stats().received, 41);
    uav.close().await;
    ugv.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_cut_at_random_moments_lose_and_duplicate_nothing() {
    const N: u64 = 400;
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("cuts", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let proxy = Proxy::start(port).await;
    let uav = start(setup("cuts", UAV, UGV, vec![], vec![tcp(proxy.port)], dir.path())).await;
    let mut at_ugv = ugv.subscribe();

    // The cutter: seeded random outages of 50–800 ms, 100–600 ms apart, while victims flow.
    let cutter = tokio::spawn(async move {
        let mut rng = rng::Rng::new(0x5eed_cafe);
        for _ in 0..8 {
            tokio::time::sleep(Duration::from_millis(100 + rng.range(0, 500))).await;
            proxy.set_cut(true);
            tokio::time::sleep(Duration::from_millis(50 + rng.range(0, 750))).await;
            proxy.set_cut(false);
        }
        proxy
    });
    for n in 0..N {
        uav.send(messages::victim(uav_id(), n)).unwrap();
        tokio::time::sleep(Duration::from_millis(8)).await;
    }
    let proxy = cutter.await.unwrap();

    let mut got = Vec::new();
    receive_until(&mut at_ugv, &mut got, |g| victim_numbers(g).len() as u64 >= N).await;
    // A moment more: nothing else may arrive.
    tokio::time::sleep(Duration::from_millis(500)).await;
    while let Some(d) = at_ugv.try_recv() {
        got.push(d);
    }
    assert_eq!(victim_numbers(&got), (0..N).collect::<Vec<_>>(), "each exactly once, in order");
    assert!(proxy.connections.load(Ordering::Relaxed) > 1, "the cuts closed connections");
    let report = uav.report();
    assert!(report.resent > 0, "the outages cost resends: {report:?}");
    wait_for("every victim acknowledged", || uav.report().outbox.is_empty()).await;
    uav.close().await;
    ugv.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_receiver_is_replayed_what_it_had_acknowledged() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("replay", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let uav = start(setup("replay", UAV, UGV, vec![], vec![tcp(port)], dir.path())).await;
    let mut sub = ugv.subscribe();
    for n in 0..30 {
        uav.send(messages::victim(uav_id(), n)).unwrap();
    }
    let mut got = Vec::new();
    receive_until(&mut sub, &mut got, |g| g.len() >= 30).await;
    wait_for("every victim acknowledged", || uav.report().outbox.is_empty()).await;
    let ids: Vec<_> = got.iter().map(|d| d.id).collect();

    // The ground vehicle restarts from its store: a new subscriber is told the 30 again,
    // with the same identities, then what arrives after.
    ugv.close().await;
    drop(sub);
    let ugv = start(setup("replay", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let mut sub = ugv.subscribe();
    let mut replayed = Vec::new();
    receive_until(&mut sub, &mut replayed, |g| g.len() >= 30).await;
    assert_eq!(victim_numbers(&replayed), (0..30).collect::<Vec<_>>());
    assert_eq!(replayed.iter().map(|d| d.id).collect::<Vec<_>>(), ids, "the same identities");
    for n in 30..35 {
        uav.send(messages::victim(uav_id(), n)).unwrap();
    }
    receive_until(&mut sub, &mut replayed, |g| g.len() >= 35).await;
    assert_eq!(victim_numbers(&replayed), (0..35).collect::<Vec<_>>(), "nothing delivered twice");
    uav.close().await;
    ugv.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_quota_refuses_never_drop_sends_and_raises_a_critical_alarm() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = setup("quota", UAV, UGV, vec![], vec![tcp(free_port())], dir.path());
    s.store.quota_bytes = 4096;
    let uav = start(s).await;
    let alarms = AlarmBoard::new();
    uav.attach(alarms.clone(), PanelBoard::new());
    let mut accepted = 0u64;
    let err = loop {
        match uav.send(messages::victim(uav_id(), accepted)) {
            Ok(()) => accepted += 1,
            Err(e) => break e,
        }
        assert!(accepted < 1000, "the quota never filled");
    };
    assert!(matches!(err, LinkError::QuotaFull { limit: 4096, .. }), "{err}");
    assert!(accepted > 10, "{accepted} victims fit in 4 KiB");
    let alarm = alarms.snapshot().into_iter().find(|a| a.key == QUOTA_ALARM).expect("the alarm is raised");
    assert_eq!(alarm.severity, Severity::Critical);
    assert!(uav.send(messages::victim(uav_id(), accepted)).is_err(), "still full: nothing was acknowledged");
    assert_eq!(uav.report().refused_quota_full, 2);
    uav.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_from_outside_the_fleet_are_refused_and_counted() {
    use glide_link::shell::keyexpr::frames_for;
    use glide_link::shell::session::{self, SessionSetup};
    use glide_link::{Composer, FleetKey, KeyId, Keyring};

    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("outside", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let mut sub = ugv.subscribe();
    // An intruder on the network: a plain Zenoh peer that knows the key expression.
    let intruder =
        session::open(&SessionSetup { listen: vec![], connect: vec![tcp(port)], lease_ms: 1000 }).await.unwrap();
    let key = frames_for("outside", UGV.1);
    // A victim sealed with a key that is not the fleet's, claiming to come from the UAV.
    let wrong = Keyring::new(KeyId(1), &FleetKey::from_bytes([0x13; 32]));
    let mut composer = Composer::new(uav_id(), 1, wrong, 1_000_000);
    let prepared = composer.prepare(&messages::victim(uav_id(), 0)).unwrap();
    let forged = composer.seal(VehicleId(UGV.0), &prepared, 0, [7; 16]).unwrap();
    // Put both until the intruder's session is connected and both are refused.
    let end = tokio::time::Instant::now() + DEADLINE;
    loop {
        let report = ugv.report();
        if report.rejected["malformed"] > 0 && report.rejected["unauthenticated"] > 0 {
            break;
        }
        assert!(tokio::time::Instant::now() < end, "not refused: {report:?}");
        intruder.put(&key, b"not a link frame".to_vec()).await.unwrap();
        intruder.put(&key, forged.frame.to_vec()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(sub.try_recv().is_none(), "nothing from outside is delivered");
    assert_eq!(ugv.report().delivered, 0);
    let _ = intruder.close().await;
    ugv.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_victim_overtakes_an_obstacle_backlog_when_the_link_returns() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let ugv = start(setup("overtake", UGV, UAV, vec![tcp(port)], vec![], dir.path())).await;
    let proxy = Proxy::start(port).await;
    let uav = start(setup("overtake", UAV, UGV, vec![], vec![tcp(proxy.port)], dir.path())).await;
    let mut sub = ugv.subscribe();
    uav.send(messages::heartbeat(uav_id(), 0)).unwrap();
    let mut got = Vec::new();
    receive_until(&mut sub, &mut got, |g| !g.is_empty()).await;
    proxy.set_cut(true);
    for n in 0..300 {
        uav.send_with_receipt(messages::obstacle(uav_id(), n)).unwrap().durable().await.unwrap();
    }
    uav.send_with_receipt(messages::victim(uav_id(), 0)).unwrap().durable().await.unwrap();
    // Past the peer's silence limit, as in a real outage.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    proxy.set_cut(false);
    let mut after = Vec::new();
    receive_until(&mut sub, &mut after, |g| {
        g.iter().filter(|d| d.message.kind() == MessageKind::ObstacleReport).count() >= 300
            && g.iter().any(|d| d.message.kind() == MessageKind::VictimDetection)
    })
    .await;
    // The victim was queued after all 300 obstacles, of which only a window (256) was in
    // flight with it: it arrives before the obstacles beyond the window.
    let kinds: Vec<MessageKind> =
        after.iter().map(|d| d.message.kind()).filter(|k| *k != MessageKind::Heartbeat).collect();
    let victim_at = kinds.iter().position(|k| *k == MessageKind::VictimDetection).expect("the victim arrives");
    assert!(victim_at <= 256, "the victim arrived after {victim_at} obstacles");
    uav.close().await;
    ugv.close().await;
}
