//! The control channel against a live tree: status, kill, reset over the Unix socket.

mod support;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::control::{request, socket_path, ControlServer, Request};
use glide_runtime::supervisor::{
    Backoff, ChildState, Hardware, RestartIntensity, RestartType, Strategy, SupervisionTree, SupervisorSpec,
};
use support::supervisor::*;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glide-ctl-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

async fn ask(socket: PathBuf, req: Request) -> glide_runtime::control::Response {
    tokio::task::spawn_blocking(move || request(&socket, &req, DEADLINE)).await.unwrap().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn status_and_kill_over_the_socket() {
    let journal = Journal::default();
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 3, period: Duration::from_secs(60) })
        .child(probe("heartbeat", RestartType::Permanent, &journal, StartPlan::default()));
    let tree =
        Arc::new(SupervisionTree::new("ugv", spec, Arc::new(RecordingHook::default()), Hardware::Simulated).unwrap());
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let dir = temp_dir("status");
    let socket = socket_path(Some(&dir), "glide", "ugv");
    let server = ControlServer::bind(&socket, tree.clone()).unwrap();
    let mode = std::fs::metadata(&socket).map(|m| std::os::unix::fs::PermissionsExt::mode(&m.permissions())).unwrap();
    assert_eq!(mode & 0o777, 0o600);
    // A second process for the same vehicle is refused while this one answers.
    assert!(ControlServer::bind(&socket, tree.clone()).is_err());

    let r = ask(socket.clone(), Request::Status).await;
    let status = r.status.unwrap();
    assert_eq!(status.mode, "running");
    let hb = status.actors.iter().find(|a| a.path == "ugv/heartbeat").unwrap();
    assert_eq!((hb.state, hb.incarnation, hb.restarts), (ChildState::Running, 1, 0));

    assert!(ask(socket.clone(), Request::Kill { path: "ugv/heartbeat".into() }).await.ok);
    started(&mut events, "ugv/heartbeat", 2).await;
    let status = ask(socket.clone(), Request::Status).await.status.unwrap();
    let hb = status.actors.iter().find(|a| a.path == "ugv/heartbeat").unwrap();
    assert_eq!((hb.state, hb.incarnation, hb.restarts), (ChildState::Running, 2, 1));

    let r = ask(socket.clone(), Request::Kill { path: "nobody".into() }).await;
    assert!(!r.ok && r.error.unwrap().contains("no actor"));
    let r = ask(socket.clone(), Request::Reset).await;
    assert!(!r.ok);

    drop(server);
    assert!(!socket.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The watchdog's probe goes through the root's mailbox: it answers while the root takes
/// messages, not while the root is stuck in a child's start, and not once stopped.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ping_answers_only_while_the_root_takes_messages() {
    let journal = Journal::default();
    let gate = Arc::new(tokio::sync::Semaphore::new(0));
    let plan = StartPlan { gate: Some(gate.clone()), ..StartPlan::default() };
    let calls = plan.calls.clone();
    let spec = SupervisorSpec::new(Strategy::OneForOne).with_backoff(Backoff::NONE).child(probe(
        "heartbeat",
        RestartType::Permanent,
        &journal,
        plan,
    ));
    let tree = SupervisionTree::new("ugv", spec, Arc::new(RecordingHook::default()), Hardware::Simulated).unwrap();
    assert!(!tree.ping(Duration::from_millis(10)).await, "no root before start");
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    assert!(tree.ping(DEADLINE).await);

    // The restart's pre_start waits on the gate, inside the root's handler.
    tree.kill("heartbeat").unwrap();
    let restarting = calls.clone();
    assert!(tokio::task::spawn_blocking(move || eventually(
        || restarting.load(std::sync::atomic::Ordering::SeqCst) == 2
    ))
    .await
    .unwrap());
    assert!(!tree.ping(Duration::from_millis(200)).await, "a root stuck in a start must not answer");
    gate.add_permits(1);
    started(&mut events, "ugv/heartbeat", 2).await;
    assert!(tree.ping(DEADLINE).await);

    tree.shutdown().await.unwrap();
    assert!(!tree.ping(Duration::from_millis(10)).await, "a stopped root does not answer");
}
