//! The durable store: reopening, acknowledgements, marks, the quota, and a writer killed
//! mid-stream losing nothing it had reported durable.

mod support;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use glide_link::frame::Frame;
use glide_link::seal::open_data;
use glide_link::{parse, Floor, LinkStore, Mark, Persist, SendError, StoreConfig, StoreError, Stream};
use glide_messages::{decode_frame, VehicleId, WireMessage};

use support::messages;
use support::sim::fleet_keyring;

const UAV: VehicleId = VehicleId(1);
const SCOUT: VehicleId = VehicleId(2);
const UGV: VehicleId = VehicleId(3);
const LIFETIME_US: u64 = 2_000_000;

fn config(quota_bytes: u64) -> StoreConfig {
    StoreConfig { scout_task_lifetime_us: LIFETIME_US, ..StoreConfig::new(UAV, quota_bytes) }
}

fn open(path: &Path, quota_bytes: u64) -> (LinkStore, glide_link::Restored) {
    LinkStore::open(path, config(quota_bytes), fleet_keyring()).expect("the store opens")
}

/// The message a stored frame carries.
fn message_of(frame: &[u8]) -> WireMessage {
    let Ok(Frame::Data(data)) = parse(frame) else { panic!("not a data frame") };
    decode_frame(&open_data(&fleet_keyring(), &data).expect("authentic")).expect("a message")
}

#[test]
fn reopening_keeps_unacknowledged_entries_byte_for_byte_and_bumps_the_epoch() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.redb");
    let (store, restored) = open(&path, 1 << 20);
    assert_eq!(store.epoch(), 1);
    assert!(restored.outbox.is_empty());
    let mut frames = Vec::new();
    for n in 1..=5 {
        let sent = store.send(UGV, &messages::victim(UAV, n), n).unwrap();
        assert_eq!((sent.entry.key.epoch, sent.entry.key.seq), (1, n));
        frames.push(sent.entry.frame.clone());
        sent.receipt.wait().unwrap();
    }
    store.acknowledge(UGV, Stream::Victims, 1, 2).unwrap();
    store.flush().unwrap().wait().unwrap();
    assert_eq!(store.len(), 3);
    drop(store);

    let (store, restored) = open(&path, 1 << 20);
    assert_eq!(store.epoch(), 2);
    let kept: Vec<_> = restored.outbox.iter().map(|e| (e.key.seq, e.frame.clone())).collect();
    assert_eq!(kept, vec![(3, frames[2].clone()), (4, frames[3].clone()), (5, frames[4].clone())]);
    assert_eq!(message_of(&kept[0].1), messages::victim(UAV, 3));
    // The new boot numbers from 1 again, under its own epoch.
    let sent = store.send(UGV, &messages::victim(UAV, 6), 0).unwrap();
    assert_eq!((sent.entry.key.epoch, sent.entry.key.seq), (2, 1));
    sent.receipt.wait().unwrap();
    drop(store);
    let (store, _) =
        LinkStore::open(&path, StoreConfig { min_epoch: 1_000, ..config(1 << 20) }, fleet_keyring()).unwrap();
    assert_eq!(store.epoch(), 1_000, "a floor from the wall clock lifts the epoch");
}

#[test]
fn the_receivers_marks_and_floors_survive_a_reopen() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.redb");
    let (store, _) = open(&path, 1 << 20);
    let mark = |epoch, stream, hwm| Mark { source: SCOUT, epoch, stream, hwm };
    let first = Persist { token: 1, marks: vec![mark(4, Stream::Map, 10), mark(5, Stream::Map, 3)], floors: vec![] };
    store.record(&first).unwrap().wait().unwrap();
    // Marks only rise; a floor drops the marks of older epochs.
    let second = Persist {
        token: 2,
        marks: vec![mark(5, Stream::Map, 2), mark(5, Stream::Victims, 7)],
        floors: vec![Floor { source: SCOUT, epoch: 5 }],
    };
    store.record(&second).unwrap().wait().unwrap();
    drop(store);
    let (_, restored) = open(&path, 1 << 20);
    let marks: BTreeSet<_> = restored.marks.iter().map(|m| (m.epoch, m.stream, m.hwm)).collect();
    assert_eq!(marks, BTreeSet::from([(5, Stream::Map, 3), (5, Stream::Victims, 7)]));
    assert_eq!(restored.floors, vec![Floor { source: SCOUT, epoch: 5 }]);
}

#[test]
fn the_quota_evicts_expired_then_latest_only_entries_then_refuses_never_drop_sends() {
    let dir = tempfile::tempdir().unwrap();
    let (probe, _) = open(&dir.path().join("probe.redb"), 1 << 20);
    let size = |msg: &WireMessage| probe.send(UGV, msg, 0).unwrap().entry.frame.len() as u64;
    let task_len = size(&messages::scout_task(UGV, SCOUT, 0));
    let state_len = size(&messages::vehicle_state(UAV, 0));
    let victim_len = size(&messages::victim(UAV, 0));
    drop(probe);

    let quota = task_len + state_len + 2 * victim_len;
    let (store, _) = open(&dir.path().join("link.redb"), quota);
    let task = store.send(SCOUT, &messages::scout_task(UGV, SCOUT, 1), 0).unwrap();
    let state = store.send(UGV, &messages::vehicle_state(UAV, 1), 0).unwrap();
    // A newer vehicle state replaces the older at once, quota or not.
    let state2 = store.send(UGV, &messages::vehicle_state(UAV, 2), 0).unwrap();
    assert_eq!(state2.evicted, vec![state.entry.key]);
    for n in 0..2 {
        assert!(store.send(UGV, &messages::victim(UAV, n), 0).unwrap().evicted.is_empty());
    }
    assert_eq!(store.used_bytes(), quota);
    // Full. Before the task's lifetime only the vehicle state can make room.
    let v = store.send(UGV, &messages::victim(UAV, 2), LIFETIME_US - 1).unwrap();
    assert_eq!(v.evicted, vec![state2.entry.key]);
    // After it, the expired task goes.
    let v = store.send(UGV, &messages::victim(UAV, 3), LIFETIME_US).unwrap();
    assert_eq!(v.evicted, vec![task.entry.key]);
    // Now only never-drop entries are left: the next is refused, clearly.
    let refused = store.send(UGV, &messages::victim(UAV, 4), LIFETIME_US).unwrap_err();
    assert!(matches!(refused, SendError::QuotaFull { needed, .. } if needed == victim_len), "{refused}");
    assert!(refused.to_string().contains("quota full"));
    // An acknowledgement frees room; the refused message did not spend a sequence number.
    v.receipt.wait().unwrap();
    store.acknowledge(UGV, Stream::Victims, 1, 1).unwrap();
    let next = store.send(UGV, &messages::victim(UAV, 4), LIFETIME_US).unwrap();
    assert_eq!(next.entry.key.seq, 5);
    next.receipt.wait().unwrap();
    drop(store);
    let (_, restored) = open(&dir.path().join("link.redb"), quota);
    let seqs: Vec<_> = restored.outbox.iter().filter(|e| e.key.stream == Stream::Victims).map(|e| e.key.seq).collect();
    assert_eq!(seqs, vec![2, 3, 4, 5]);
    assert!(restored.outbox.iter().all(|e| e.key.stream == Stream::Victims), "evictions are durable");
}

#[test]
fn scout_tasks_do_not_outlive_the_boot_whose_clock_timed_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.redb");
    let (store, _) = open(&path, 1 << 20);
    store.send(SCOUT, &messages::scout_task(UGV, SCOUT, 1), 0).unwrap().receipt.wait().unwrap();
    store.send(SCOUT, &messages::victim(UAV, 1), 0).unwrap().receipt.wait().unwrap();
    drop(store);
    let (store, restored) = open(&path, 1 << 20);
    let streams: Vec<_> = restored.outbox.iter().map(|e| e.key.stream).collect();
    assert_eq!(streams, vec![Stream::Victims]);
    assert_eq!(store.used_bytes(), restored.outbox[0].frame.len() as u64);
}

#[test]
fn two_stores_cannot_share_one_database() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.redb");
    let (_store, _) = open(&path, 1 << 20);
    let err = LinkStore::open(&path, config(1 << 20), fleet_keyring()).unwrap_err();
    assert!(matches!(err, StoreError::Open { .. }), "{err}");
}

const CHILD_DIR: &str = "GLIDE_LINK_TEST_CHILD_DIR";
const DURABLE_FIRST: u64 = 150;
const IN_FLIGHT_AT_ABORT: u64 = 100;

/// Run only as the child of `an_aborted_writer_loses_nothing_it_reported_durable`: sends,
/// reports each durable entry on stdout, then aborts with writes in flight.
#[test]
#[ignore = "the child process of an_aborted_writer_loses_nothing_it_reported_durable"]
fn child_sends_then_aborts() {
    let Some(dir) = std::env::var_os(CHILD_DIR) else { return };
    let (store, _) = open(&Path::new(&dir).join("link.redb"), 1 << 24);
    for n in 0..DURABLE_FIRST {
        let sent = store.send(UGV, &messages::victim(UAV, n), n).unwrap();
        sent.receipt.wait().unwrap();
        println!("durable {} {} {n}", sent.entry.key.epoch, sent.entry.key.seq);
    }
    let marks = Persist {
        token: 1,
        marks: vec![Mark { source: SCOUT, epoch: 9, stream: Stream::Map, hwm: 77 }],
        floors: vec![],
    };
    store.record(&marks).unwrap().wait().unwrap();
    println!("marks durable");
    let mut pending = Vec::new();
    for n in DURABLE_FIRST..DURABLE_FIRST + IN_FLIGHT_AT_ABORT {
        pending.push(store.send(UGV, &messages::victim(UAV, n), n).unwrap());
        if let Some(done) = pending.iter().position(|s| s.receipt.is_durable()) {
            let s = pending.remove(done);
            println!("durable {} {} {}", s.entry.key.epoch, s.entry.key.seq, s.entry.key.seq - 1);
        }
    }
    std::process::abort();
}

#[test]
fn an_aborted_writer_loses_nothing_it_reported_durable() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "child_sends_then_aborts", "--nocapture", "--test-threads=1"])
        .env(CHILD_DIR, dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(!output.status.success(), "the child aborts: {stdout}");
    let durable: Vec<(u32, u64, u64)> = stdout
        .lines()
        .filter_map(|l| l.find("durable ").map(|at| &l[at + "durable ".len()..]))
        .map(|l| {
            let f: Vec<u64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            (f[0] as u32, f[1], f[2])
        })
        .collect();
    assert!(durable.len() as u64 >= DURABLE_FIRST, "{stdout}");
    assert!(stdout.contains("marks durable"));

    let (store, restored) = open(&dir.path().join("link.redb"), 1 << 24);
    assert_eq!(store.epoch(), 2);
    for (epoch, seq, n) in &durable {
        let entry = restored.outbox.iter().find(|e| e.key.epoch == *epoch && e.key.seq == *seq);
        let entry = entry.unwrap_or_else(|| panic!("durable entry {epoch}/{seq} lost"));
        assert_eq!(message_of(&entry.frame), messages::victim(UAV, *n));
    }
    // What survived is a prefix of the stream: no gap for the receiver to wait on.
    let seqs: Vec<u64> = restored.outbox.iter().map(|e| e.key.seq).collect();
    assert_eq!(seqs, (1..=seqs.len() as u64).collect::<Vec<_>>());
    assert!(restored.marks.contains(&Mark { source: SCOUT, epoch: 9, stream: Stream::Map, hwm: 77 }));
}
