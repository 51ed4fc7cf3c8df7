//! A Python process publishing through iceoryx2's Python bindings wakes a Rust subscriber via
//! the event service; its frame arrives intact and a malformed one is rejected.
//!
//! Needs the `iceoryx2` Python package (0.10, scripts/requirements.txt): run scripts/setup,
//! or point `GLIDE_PYTHON` at an interpreter that has it.

mod support;

use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use glide_runtime::shm::{ImageSubscriber, ShmNode, ShmReceiveError};
use support::shm::*;

// Liveness bound (Python start-up on a loaded machine), not a speed claim.
const DEADLINE: Duration = Duration::from_secs(60);

fn python() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let python = std::env::var_os("GLIDE_PYTHON").map(PathBuf::from).unwrap_or_else(|| root.join(".venv/bin/python"));
    let probe = Command::new(&python).args(["-c", "import iceoryx2"]).output();
    match probe {
        Ok(out) if out.status.success() => python,
        _ => panic!(
            "{} cannot import iceoryx2: run scripts/setup (or set GLIDE_PYTHON to a Python with iceoryx2==0.10.0)",
            python.display()
        ),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_publisher_wakes_rust_subscriber() {
    let python = python();
    let prefix = unique_prefix("python");
    let cfg = config(&prefix);
    let node = ShmNode::open("glide-test-py-subscriber", Duration::from_millis(500)).unwrap();
    // Creates the sized services; the Python side opens them.
    let subscriber = ImageSubscriber::camera(&node, &cfg).unwrap().into_async().unwrap();
    let (width, height, frame_id) = (640u32, 480u32, 9u64);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/shm_image_publisher.py");
    let mut child = Command::new(python)
        .arg(script)
        .args([cfg.service_name(&cfg.camera), frame_id.to_string(), width.to_string(), height.to_string()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();

    // The first sample's header claims one row fewer than its payload holds: dropped, named.
    let err = subscriber.receive(DEADLINE).await.unwrap_err();
    assert!(matches!(err, ShmReceiveError::BadHeader { .. }), "{err}");
    let frame = subscriber.receive(DEADLINE).await.expect("the Python frame");
    let h = *frame.header();
    assert_eq!((h.frame_id, h.width, h.height, h.stride, h.pixel_format), (frame_id, width, height, width * 3, 1));
    let pixels = frame.payload();
    assert_eq!(pixels.len(), (width * height * 3) as usize);
    assert!(pixels.iter().enumerate().all(|(i, &b)| b == pattern(frame_id, i)), "pixels differ");
    drop(frame);

    let mut out = BufReader::new(child.stdout.take().unwrap());
    read_marker(&mut out, "PUBLISHED");
    child.stdin.take().unwrap().write_all(b"done\n").unwrap();
    assert!(child.wait().unwrap().success());
}
