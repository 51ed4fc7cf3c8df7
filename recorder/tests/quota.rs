//! Rotation and the disk quota: the oldest files go first, never the current one, and the
//! alarm stands (views stop, core inputs go on) when the quota cannot be met.

use std::path::Path;

use glide_recorder::foxglove::WellKnown;
use glide_recorder::{Alarm, ChannelSpec, FileMetadata, Recorder, RecorderConfig, Written};

fn mcap_files(dir: &Path) -> Vec<(String, u64)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.path().extension().is_some_and(|x| x == "mcap"))
        .map(|e| (e.file_name().to_string_lossy().into_owned(), e.metadata().unwrap().len()))
        .collect();
    files.sort();
    files
}

/// Incompressible bytes, so that sizes on disk follow what is written.
fn noise(seed: u64, n: usize) -> Vec<u8> {
    let mut x = seed | 1;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect()
}

fn config(dir: &Path, max_file_bytes: u64, quota_bytes: u64) -> RecorderConfig {
    RecorderConfig {
        dir: dir.to_owned(),
        max_file_bytes,
        quota_bytes,
        chunk_interval_s: 0.1,
        sync_chunks: false,
        ..RecorderConfig::default()
    }
}

const T0: u64 = 1_735_689_600_000_000_000;

#[test]
fn rotation_removes_the_oldest_files_to_stay_under_the_quota() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = Recorder::rotating(config(dir.path(), 40_000, 130_000), "ugv", FileMetadata::new()).unwrap();
    let core = rec.channel(ChannelSpec::core_input("/ugv/core/x", "X"));
    let view = rec.channel(WellKnown::Log.channel("/ugv/log"));
    let mut first_name = None;
    for i in 0..400u64 {
        let t = T0 + i * 50_000_000;
        assert_eq!(rec.write(t, core, &noise(i, 1000)).unwrap(), Written::Recorded);
        assert_eq!(rec.write(t, view, br#"{"message":"x"}"#).unwrap(), Written::Recorded);
        first_name.get_or_insert_with(|| rec.current_file().unwrap().file_name().unwrap().to_owned());
    }
    let current = rec.current_file().unwrap().to_owned();
    let files = mcap_files(dir.path());
    let used: u64 = files.iter().map(|f| f.1).sum();
    assert!(files.len() >= 2, "rotated: {files:?}");
    assert!(used <= 130_000 + 40_000, "{used} bytes: {files:?}");
    assert!(rec.stats().files_removed >= 3, "{:?}", rec.stats());
    let first = first_name.unwrap().to_string_lossy().into_owned();
    assert_eq!(first, "ugv-20250101T000000Z-0001.mcap");
    assert!(!files.iter().any(|f| f.0 == first), "the oldest file went first: {files:?}");
    assert!(current.exists() && files.iter().any(|f| current.ends_with(&f.0)), "the current file stays");
    assert!(rec.alarms().is_empty(), "{:?}", rec.alarms());
    rec.finish().unwrap();
    // Every kept file is complete except the current one, and reads on its own.
    for (name, _) in &files {
        let r = glide_recorder::read::read_file(&dir.path().join(name)).unwrap();
        assert!(r.metadata(glide_recorder::metadata::BUILD).is_some(), "{name} carries its metadata");
        assert!(r.messages_of("/ugv/core/x").count() > 0, "{name}");
    }
}

#[test]
fn every_rotated_file_starts_with_the_latest_message_of_each_latched_channel() {
    let dir = tempfile::tempdir().unwrap();
    let mut rec = Recorder::rotating(config(dir.path(), 20_000, u64::MAX), "ugv", FileMetadata::new()).unwrap();
    let setup = rec.channel(ChannelSpec::core_input("/ugv/core/setup", "S").latched());
    let core = rec.channel(ChannelSpec::core_input("/ugv/core/x", "X"));
    rec.write(T0, setup, b"first setup").unwrap();
    for i in 0..100u64 {
        let t = T0 + i * 50_000_000;
        if i == 50 {
            rec.write(t, setup, b"second setup").unwrap();
        }
        rec.write(t, core, &noise(i, 1000)).unwrap();
    }
    rec.finish().unwrap();
    let files = mcap_files(dir.path());
    assert!(files.len() >= 4, "rotated: {files:?}");
    let mut seen = Vec::new();
    for (name, _) in &files {
        let r = glide_recorder::read::read_file(&dir.path().join(name)).unwrap();
        let first = r.messages.first().unwrap();
        assert_eq!(r.channel("/ugv/core/setup"), Some(first.channel), "{name} starts with the setup");
        let setups: Vec<_> = r.messages_of("/ugv/core/setup").map(|m| m.data.clone()).collect();
        seen.push(setups.last().unwrap().clone());
        assert!(r.messages_of("/ugv/core/x").count() > 0, "{name}");
    }
    assert_eq!(seen.first().unwrap(), b"first setup");
    assert_eq!(seen.last().unwrap(), b"second setup", "the latest one is latched");
}

#[test]
fn a_quota_that_cannot_be_met_stops_views_and_raises_the_alarm() {
    let dir = tempfile::tempdir().unwrap();
    // An older recording in the directory counts and goes first.
    std::fs::write(dir.path().join("old-run.mcap"), vec![0u8; 5_000]).unwrap();
    let mut rec = Recorder::rotating(config(dir.path(), 1 << 30, 20_000), "ugv", FileMetadata::new()).unwrap();
    let core = rec.channel(ChannelSpec::core_input("/ugv/core/x", "X"));
    let view = rec.channel(WellKnown::Log.channel("/ugv/log"));
    let (mut dropped, mut core_written) = (0, 0);
    for i in 0..100u64 {
        let t = T0 + i * 50_000_000;
        if rec.write(t, view, &noise(i + 7, 300)).unwrap() == Written::Dropped {
            dropped += 1;
        }
        if rec.write(t, core, &noise(i, 1000)).unwrap() == Written::Recorded {
            core_written += 1;
        }
    }
    assert!(!dir.path().join("old-run.mcap").exists(), "the older file was removed first");
    assert!(
        rec.alarms()
            .iter()
            .any(|a| matches!(a, Alarm::QuotaExceeded { quota_bytes: 20_000, used_bytes } if *used_bytes > 20_000)),
        "{:?}",
        rec.alarms()
    );
    assert!(dropped > 50, "views stopped: {dropped} dropped");
    assert_eq!(core_written, 100, "core inputs are never dropped");
    assert_eq!(rec.stats().views_dropped, dropped);
    let path = rec.finish().unwrap().unwrap();
    let r = glide_recorder::read::read_file(&path).unwrap();
    assert_eq!(r.messages_of("/ugv/core/x").count(), 100);
    assert!(r.truncated.is_none(), "{:?}", r.truncated);
}
