//! The live front: core inputs are never dropped while their queue has room; one past it
//! marks the file not replayable and raises the alarm; views are dropped first.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use glide_recorder::foxglove::WellKnown;
use glide_recorder::metadata::NOT_REPLAYABLE;
use glide_recorder::{ChannelSpec, FileMetadata, Pushed, Recorder, RecorderConfig, RecorderQueue};

#[test]
fn an_overflowing_core_queue_marks_the_file_not_replayable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.mcap");
    let cfg = RecorderConfig { core_queue: 8, view_queue: 4, sync_chunks: false, ..RecorderConfig::default() };
    let mut rec = Recorder::single_file(&path, cfg, FileMetadata::new()).unwrap();
    let core = rec.channel(ChannelSpec::core_input("/core", "u64"));
    let view = rec.channel(WellKnown::Log.channel("/log"));
    let clock = Arc::new(AtomicU64::new(1));
    let c = clock.clone();
    let (queue, thread): (RecorderQueue, _) = RecorderQueue::spawn(rec, move || c.load(Ordering::Relaxed)).unwrap();
    // A burst faster than any disk: everything is pushed before the writer can run far.
    let mut lost = 0;
    let mut dropped = 0;
    for i in 0..20_000u64 {
        clock.store(i, Ordering::Relaxed);
        match queue.push(i, core, i.to_le_bytes().to_vec()) {
            Pushed::CoreInputLost => lost += 1,
            p => assert_eq!(p, Pushed::Queued),
        }
        if queue.push(i, view, b"{}".to_vec()) == Pushed::ViewDropped {
            dropped += 1;
        }
    }
    assert!(lost > 0 && dropped > 0, "the burst overflowed both queues ({lost} lost, {dropped} dropped)");
    let path = thread.close().unwrap().unwrap();
    let r = glide_recorder::read::read_file(&path).unwrap();
    assert_eq!(r.messages_of("/core").count() as u64, 20_000 - lost, "every queued core input is written");
    let mark = r.metadata(NOT_REPLAYABLE).expect("the file is marked not replayable");
    assert!(mark["lost_core_inputs"].parse::<u64>().unwrap() > 0);
}

#[test]
fn a_queue_with_room_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = RecorderConfig { sync_chunks: false, ..RecorderConfig::default() };
    let mut rec = Recorder::single_file(&dir.path().join("q.mcap"), cfg, FileMetadata::new()).unwrap();
    let core = rec.channel(ChannelSpec::core_input("/core", "u64"));
    let (queue, thread) = RecorderQueue::spawn(rec, || 0).unwrap();
    for i in 0..1000u64 {
        assert_eq!(queue.push(i, core, i.to_le_bytes().to_vec()), Pushed::Queued);
    }
    let (alarms, _) = queue.health();
    assert!(alarms.is_empty(), "{alarms:?}");
    let path = thread.close().unwrap().unwrap();
    let r = glide_recorder::read::read_file(&path).unwrap();
    assert_eq!(r.messages_of("/core").count(), 1000);
    assert!(r.metadata(NOT_REPLAYABLE).is_none());
    assert_eq!(queue.push(0, core, vec![]), Pushed::Closed);
}
