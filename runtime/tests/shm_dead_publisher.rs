//! A subscriber whose publisher process is SIGKILLed returns within its timeout, and the
//! next node to start removes the dead node's resources.

mod support;

use std::io::BufReader;
use std::time::{Duration, Instant};

use glide_messages::geometry::CellBox;
use glide_messages::shm::GridHeader;
use glide_runtime::shm::{list_nodes, GridPublisher, GridSubscriber, ShmNode, ShmReceiveError};
use support::shm::*;

const WAIT: Duration = Duration::from_millis(300);
// Liveness bound for a loaded machine; far above WAIT, far below a hang.
const LIVENESS: Duration = Duration::from_secs(20);

fn header(seq: u64) -> GridHeader {
    GridHeader {
        origin_x_m: -75.0,
        origin_y_m: -75.0,
        resolution_m: 0.5,
        width: 300,
        height: 300,
        seq,
        changed: CellBox { x0: 0, y0: 0, x1: 300, y1: 300 },
    }
}

/// A grid publisher that sends one window, says so, then waits to be killed.
#[test]
#[ignore = "helper process, run by the tests below"]
fn helper_grid_publisher() {
    if std::env::var(ROLE_ENV).as_deref() != Ok("grid-publisher") {
        return;
    }
    let cfg = config(&std::env::var(PREFIX_ENV).unwrap());
    let node = ShmNode::open("glide-test-grid-publisher", Duration::from_millis(500)).unwrap();
    let publisher = GridPublisher::grid(&node, &cfg).unwrap();
    publisher.publish_copy(header(1), &vec![1u8; 300 * 300]).unwrap();
    println!("SENT");
    let mut line = String::new();
    // Blocks until killed (or the parent goes away).
    std::io::stdin().read_line(&mut line).unwrap();
}

fn start_publisher(prefix: &str) -> std::process::Child {
    let mut child = spawn_helper("helper_grid_publisher", "grid-publisher", prefix);
    read_marker(&mut BufReader::new(child.stdout.as_mut().unwrap()), "SENT");
    child
}

#[test]
fn subscriber_of_a_killed_publisher_times_out() {
    let prefix = unique_prefix("dead-sync");
    let cfg = config(&prefix);
    let node = ShmNode::open("glide-test-grid-subscriber", Duration::from_millis(500)).unwrap();
    let subscriber = GridSubscriber::grid(&node, &cfg).unwrap();
    let mut child = start_publisher(&prefix);
    let first = subscriber.receive_timeout(LIVENESS).expect("the window sent before the kill");
    assert_eq!(first.header().seq, 1);
    assert!(first.payload().iter().all(|&c| c == 1));
    drop(first);

    child.kill().unwrap(); // SIGKILL: no destructor runs in the publisher
    let status = child.wait().unwrap();
    assert!(!status.success());

    let started = Instant::now();
    let err = subscriber.receive_timeout(WAIT).unwrap_err();
    assert!(matches!(err, ShmReceiveError::Timeout { .. }), "{err}");
    let waited = started.elapsed();
    assert!(waited >= WAIT, "returned before its timeout: {waited:?}");
    assert!(waited < LIVENESS, "hung for {waited:?}");

    // The killed process left its node behind; once a node has started (and cleaned up),
    // nothing of the dead process remains registered.
    let pid = child.id() as i32;
    let _next = ShmNode::open("glide-test-after-kill", Duration::from_secs(5)).unwrap();
    let left: Vec<_> = list_nodes().unwrap().into_iter().filter(|n| n.pid == Some(pid)).collect();
    assert!(left.is_empty(), "the killed publisher's node is still registered: {left:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn async_subscriber_of_a_killed_publisher_times_out() {
    let prefix = unique_prefix("dead-async");
    let cfg = config(&prefix);
    let node = ShmNode::open("glide-test-async-subscriber", Duration::from_millis(500)).unwrap();
    let subscriber = GridSubscriber::grid(&node, &cfg).unwrap().into_async().unwrap();
    let mut child = start_publisher(&prefix);
    let first = subscriber.receive(LIVENESS).await.expect("the window sent before the kill");
    assert_eq!(first.header().seq, 1);
    drop(first);
    child.kill().unwrap();
    child.wait().unwrap();

    let started = Instant::now();
    let err = tokio::time::timeout(LIVENESS, subscriber.receive(WAIT)).await.expect("receive hung").unwrap_err();
    assert!(matches!(err, ShmReceiveError::Timeout { .. }), "{err}");
    assert!(started.elapsed() >= WAIT);
}
