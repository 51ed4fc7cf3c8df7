//! A process killed with SIGKILL mid-recording leaves a file that reads up to its last
//! closed chunk, with the Rust reader and with Python's `mcap` reader.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use glide_recorder::foxglove::WellKnown;
use glide_recorder::{ChannelSpec, FileMetadata, Recorder, RecorderConfig};

const CHILD: &str = "GLIDE_RECORDER_SIGKILL_CHILD";

fn utc_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos() as u64
}

/// The child: records until it is killed (a no-op in a normal test run).
#[test]
fn child_records_until_killed() {
    let Some(path) = std::env::var_os(CHILD) else { return };
    let cfg = RecorderConfig { chunk_interval_s: 0.2, ..RecorderConfig::default() };
    let mut rec = Recorder::single_file(Path::new(&path), cfg, FileMetadata::new()).unwrap();
    let core = rec.channel(ChannelSpec::core_input("/core", "u64"));
    let view = rec.channel(WellKnown::Log.channel("/log"));
    for i in 0u64.. {
        let t = utc_ns();
        rec.write(t, core, &i.to_le_bytes()).unwrap();
        rec.write(t, view, format!(r#"{{"message":"{i}"}}"#).as_bytes()).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn python() -> PathBuf {
    std::env::var_os("GLIDE_PYTHON")
        .map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python"), PathBuf::from)
}

/// Messages Python's `mcap` stream reader reads before the cut, or `None` (with the reason
/// printed) when the venv lacks `mcap`.
fn python_count(path: &Path) -> Option<u64> {
    const SCRIPT: &str = r#"
import sys
from mcap.stream_reader import StreamReader
from mcap.records import Message
n = 0
try:
    for r in StreamReader(open(sys.argv[1], "rb"), skip_magic=False).records:
        if isinstance(r, Message):
            n += 1
except Exception as e:  # the cut: a record that ends early
    print("stopped:", type(e).__name__, e, file=sys.stderr)
print(n)
"#;
    let probe = Command::new(python()).args(["-c", "import mcap"]).output();
    if !probe.as_ref().is_ok_and(|o| o.status.success()) {
        eprintln!("skipping the Python reader: {} lacks `mcap` (run scripts/setup)", python().display());
        return None;
    }
    let out = Command::new(python()).args(["-c", SCRIPT]).arg(path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    Some(String::from_utf8_lossy(&out.stdout).trim().parse().unwrap())
}

#[test]
fn a_killed_recording_reads_up_to_its_last_closed_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_records_until_killed", "--nocapture", "--test-threads=1"])
        .env(CHILD, &path)
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    // Past a few chunk closes, then SIGKILL (what `Child::kill` sends on Unix).
    while started.elapsed() < Duration::from_millis(1500) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let killed_at = utc_ns();
    child.kill().unwrap();
    child.wait().unwrap();
    let rec = glide_recorder::read::read_file(&path).unwrap();
    let core: Vec<u64> =
        rec.messages_of("/core").map(|m| u64::from_le_bytes(m.data[..8].try_into().unwrap())).collect();
    assert!(core.len() > 50, "{} core inputs read", core.len());
    assert!(core.iter().enumerate().all(|(i, v)| *v == i as u64), "every message up to the cut, in order");
    let last = rec.messages.iter().map(|m| m.log_time_ns).max().unwrap();
    // Chunks close every 0.2 s: at most that (plus the child's scheduling) is lost.
    assert!(killed_at - last < 700_000_000, "lost {} ms", (killed_at - last) / 1_000_000);
    assert!(rec.metadata(glide_recorder::metadata::BUILD).is_some());
    if let Some(n) = python_count(&path) {
        assert_eq!(n, rec.messages.len() as u64, "Python reads what Rust reads");
    }
}
