//! The external-localiser path: `scripts/examples/publish_pose.py`, a Python process using
//! iceoryx2's bindings, publishes `PoseSample`s into the pose service and the shell hands
//! them on as fixes with the values the script was told to send.
//!
//! Needs the `iceoryx2` Python package (0.10, scripts/requirements.txt): run scripts/setup,
//! or point `GLIDE_PYTHON` at an interpreter that has it.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use glide_pose::shell::shm::spawn_shm_pose;
use glide_pose::{FixQuality, PoseSample};
use glide_runtime::shm::ShmNode;

/// Liveness bound (Python start-up on a loaded machine), not a speed claim.
const DEADLINE: Duration = Duration::from_secs(60);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The project's Python: `GLIDE_PYTHON`, else `.venv/bin/python`, able to import iceoryx2.
fn python() -> PathBuf {
    let python = std::env::var_os("GLIDE_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let probe = Command::new(&python).args(["-c", "import iceoryx2"]).output();
    match probe {
        Ok(out) if out.status.success() => python,
        _ => panic!(
            "{} cannot import iceoryx2: run scripts/setup (or set GLIDE_PYTHON to a Python with iceoryx2==0.10.0)",
            python.display()
        ),
    }
}

#[test]
fn the_python_publisher_drives_the_pose_input() {
    let python = python();
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos();
    let service = format!("glide/test-pose-{}-{nanos}/ugv/{}", std::process::id(), PoseSample::SERVICE);
    let node = ShmNode::open(&format!("glide-test-pose-{}", std::process::id()), Duration::from_millis(500))
        .expect("an iceoryx2 node");
    let (tx, rx) = mpsc::channel();
    // The subscriber exists (and has created the service) before the first sample.
    let source = spawn_shm_pose(&node, &service, move |f| {
        let _ = tx.send(f);
    })
    .expect("the pose service");
    let mut child = Command::new(&python)
        .arg(root().join("scripts/examples/publish_pose.py"))
        .args(["--service", &service, "--x", "5", "--y", "10", "--heading-deg", "30", "--speed", "0"])
        .args(["--quality", "5", "--sigma", "0.12", "--rate", "50", "--count", "20"])
        .stdout(Stdio::null())
        .spawn()
        .expect("starting the example publisher");
    let mut fixes = Vec::new();
    while fixes.len() < 20 {
        match rx.recv_timeout(DEADLINE) {
            Ok(f) => fixes.push(f),
            Err(_) => break,
        }
    }
    let status = child.wait().expect("the publisher's exit");
    assert!(status.success(), "the publisher failed ({status}); its stderr is above");
    assert!(fixes.len() >= 19, "{} of 20 poses arrived", fixes.len());
    let now = glide_runtime::clock::monotonic_us();
    for f in &fixes {
        assert!((f.pose.x - 5.0).abs() < 1e-9 && (f.pose.y - 10.0).abs() < 1e-9, "{f:?}");
        assert!((f.pose.heading_rad - 30f64.to_radians()).abs() < 1e-9);
        assert_eq!(f.quality, FixQuality::RtkFloat);
        assert_eq!(f.position_sigma_m, Some(0.12));
        assert_eq!(f.speed_mps, Some(0.0));
        // The same host clock on both sides: a fix is older than now, by less than the test.
        assert!(f.time_us <= now && now - f.time_us < DEADLINE.as_micros() as u64, "{} vs {now}", f.time_us);
    }
    let stats = source.stats().snapshot();
    assert_eq!((stats.rejected_samples, stats.io_errors), (0, 0));
    source.stop();
}
