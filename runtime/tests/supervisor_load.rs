//! What `glide status` shows of each actor's load: its mailbox depth (sent through its
//! handle, not handled yet) and the counters it publishes.

mod support;

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::control::{request, socket_path, ControlServer, Request};
use glide_runtime::supervisor::{
    ActorStatus, Backoff, ChildSpec, Hardware, RestartIntensity, RestartType, Strategy, SupervisionTree,
    SupervisorSpec, TreeEvent,
};
use ractor::{Actor, ActorProcessingErr, ActorRef, RpcReplyPort};
use support::supervisor::*;
use tokio::sync::{Notify, Semaphore};

/// Holds a handler until the test lets it go.
#[derive(Default)]
struct Gate {
    /// Notified when the handler has taken the `Hold` message.
    entered: Notify,
    /// Notified by the test to let the handler return.
    release: Notify,
}

enum LoadMsg {
    /// Signal `entered`, then wait for `release` inside the handler.
    Hold(Arc<Gate>),
    /// One unit of work: counted in the state and in the published counter.
    Work,
    /// The units of work this incarnation has done.
    Done(RpcReplyPort<u64>),
}

/// An actor whose handler can be held, and that counts its work in a published counter.
struct Worker {
    work: Arc<AtomicU64>,
}

impl Actor for Worker {
    type Msg = LoadMsg;
    type State = u64;
    /// Waited on by `pre_start`, when set (to hold a restart open).
    type Arguments = Option<Arc<Semaphore>>;

    async fn pre_start(
        &self,
        _myself: ActorRef<LoadMsg>,
        gate: Option<Arc<Semaphore>>,
    ) -> Result<u64, ActorProcessingErr> {
        if let Some(gate) = gate {
            gate.acquire().await.expect("gate open").forget();
        }
        Ok(0)
    }

    async fn handle(&self, _myself: ActorRef<LoadMsg>, msg: LoadMsg, done: &mut u64) -> Result<(), ActorProcessingErr> {
        match msg {
            LoadMsg::Hold(gate) => {
                // `notify_one` keeps a permit when nobody waits yet: no wake-up is missed.
                gate.entered.notify_one();
                gate.release.notified().await;
            }
            LoadMsg::Work => {
                *done += 1;
                self.work.fetch_add(1, Ordering::Relaxed);
            }
            LoadMsg::Done(reply) => {
                let _ = reply.send(*done);
            }
        }
        Ok(())
    }
}

/// A worker child; restarts after the first wait for a permit of `restart_gate`, if given.
fn worker(name: &str, work: &Arc<AtomicU64>, restart_gate: Option<Arc<Semaphore>>) -> ChildSpec {
    let work = work.clone();
    ChildSpec::new(name, RestartType::Permanent, move |ctx| {
        let gate = if ctx.incarnation() > 1 { restart_gate.clone() } else { None };
        Ok((Worker { work: work.clone() }, gate))
    })
}

fn spec() -> SupervisorSpec {
    SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 10, period: Duration::from_secs(60) })
}

fn tree(spec: SupervisorSpec) -> SupervisionTree {
    SupervisionTree::new("v", spec, Arc::new(RecordingHook::default()), Hardware::Simulated).unwrap()
}

fn status_of(tree: &SupervisionTree, name: &str) -> ActorStatus {
    tree.registry().status_of(name).unwrap()
}

async fn entered(gate: &Gate) {
    tokio::time::timeout(DEADLINE, gate.entered.notified()).await.expect("the handler took the hold");
}

async fn done(h: &glide_runtime::supervisor::Handle<LoadMsg>) -> u64 {
    h.call(LoadMsg::Done, DEADLINE).await.unwrap()
}

/// N messages to an actor stuck in its handler: the held one has been taken, the N-1 after
/// it wait in the mailbox, so its depth reads N-1 while a sibling that keeps up reads 0;
/// released, it drains to 0.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_actor_shows_its_backlog_and_drains() {
    const N: u64 = 25;
    let (slow_work, quick_work) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let tree = tree(spec().child(worker("slow", &slow_work, None)).child(worker("quick", &quick_work, None)));
    tree.start().await.unwrap();
    let slow = tree.registry().handle::<LoadMsg>("slow").unwrap();
    let quick = tree.registry().handle::<LoadMsg>("quick").unwrap();

    let gate = Arc::new(Gate::default());
    slow.send(LoadMsg::Hold(gate.clone())).unwrap();
    for _ in 1..N {
        slow.send(LoadMsg::Work).unwrap();
        quick.send(LoadMsg::Work).unwrap();
    }
    entered(&gate).await;
    // The reply comes after every message sent before it (FIFO): `quick` has handled them all.
    assert_eq!(done(&quick).await, N - 1);

    let status = tree.status();
    let depth = |path: &str| status.actors.iter().find(|a| a.path == path).unwrap().mailbox_depth;
    assert_eq!(depth("v/slow"), N - 1, "the held message is being handled, the rest wait");
    assert_eq!(depth("v/quick"), 0);
    assert_eq!(depth("v"), 0, "supervisors take no messages through handles");
    assert_eq!(slow_work.load(Ordering::Relaxed), 0);

    gate.release.notify_one();
    assert_eq!(done(&slow).await, N - 1);
    let st = status_of(&tree, "slow");
    assert_eq!((st.mailbox_depth, st.lost_messages), (0, 0));
    tree.shutdown().await.unwrap();
}

/// Messages buffered while the child restarts are part of its depth; messages that died with
/// the old incarnation move from the depth to `lost_messages`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn depth_counts_the_restart_buffer_and_not_what_died() {
    let work = Arc::new(AtomicU64::new(0));
    let restart_gate = Arc::new(Semaphore::new(0));
    let tree = tree(spec().child(worker("w", &work, Some(restart_gate.clone()))));
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let h = tree.registry().handle::<LoadMsg>("w").unwrap();

    let gate = Arc::new(Gate::default());
    h.send(LoadMsg::Hold(gate.clone())).unwrap();
    for _ in 0..4 {
        h.send(LoadMsg::Work).unwrap();
    }
    entered(&gate).await;
    assert_eq!(status_of(&tree, "w").mailbox_depth, 4);

    tree.kill("w").unwrap();
    // The slot is detached (the four counted lost) before the failure is announced.
    wait_for(&mut events, |e| matches!(e, TreeEvent::Failed { path, .. } if path == "v/w")).await;
    for _ in 0..3 {
        h.send(LoadMsg::Work).unwrap();
    }
    // The new incarnation's `pre_start` is held at the gate: the three are in the buffer.
    assert_eq!(h.buffered(), 3);
    let st = status_of(&tree, "w");
    assert_eq!((st.mailbox_depth, st.lost_messages), (3, 4));

    restart_gate.add_permits(1);
    started(&mut events, "v/w", 2).await;
    assert_eq!(done(&h).await, 3, "the buffer was flushed into the new incarnation");
    let st = status_of(&tree, "w");
    assert_eq!((st.mailbox_depth, st.lost_messages), (0, 4));
    tree.shutdown().await.unwrap();
}

/// Messages that reach the actor around its handle (its own timers, a bare `ActorRef`) and
/// are taken while no handle message waits do not hide a later backlog.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn messages_around_the_handle_do_not_hide_a_later_backlog() {
    let work = Arc::new(AtomicU64::new(0));
    let tree = tree(spec().child(worker("w", &work, None)));
    tree.start().await.unwrap();
    let h = tree.registry().handle::<LoadMsg>("w").unwrap();
    let bare = h.actor_ref().unwrap();
    for _ in 0..10 {
        bare.cast(LoadMsg::Work).unwrap();
    }
    // Behind the ten in the mailbox, so answered once they are handled.
    assert_eq!(done(&h).await, 10);
    assert_eq!(status_of(&tree, "w").mailbox_depth, 0);

    let gate = Arc::new(Gate::default());
    h.send(LoadMsg::Hold(gate.clone())).unwrap();
    for _ in 0..5 {
        h.send(LoadMsg::Work).unwrap();
    }
    entered(&gate).await;
    assert_eq!(status_of(&tree, "w").mailbox_depth, 5);
    gate.release.notify_one();
    assert_eq!(done(&h).await, 15);
    let st = status_of(&tree, "w");
    assert_eq!((st.mailbox_depth, st.lost_messages), (0, 0));
    tree.shutdown().await.unwrap();
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("glide-load-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The status line exactly as it goes over the socket.
async fn raw_status(socket: PathBuf) -> String {
    tokio::task::spawn_blocking(move || {
        let mut stream = std::os::unix::net::UnixStream::connect(&socket).unwrap();
        stream.set_read_timeout(Some(DEADLINE)).unwrap();
        stream.write_all(b"{\"op\":\"status\"}\n").unwrap();
        let mut line = String::new();
        BufReader::new(stream).read_line(&mut line).unwrap();
        line
    })
    .await
    .unwrap()
}

async fn status_over(socket: PathBuf, path: &str) -> ActorStatus {
    let response = tokio::task::spawn_blocking(move || request(&socket, &Request::Status, DEADLINE)).await.unwrap();
    response.unwrap().status.unwrap().actors.into_iter().find(|a| a.path == path).unwrap()
}

/// A published counter is read on each status query over the control channel, and keeps
/// its count across a restart (the atomic is the caller's).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn published_counters_appear_in_the_status_and_survive_restarts() {
    let work = Arc::new(AtomicU64::new(0));
    let idle = Arc::new(AtomicU64::new(7));
    let spec = spec()
        .child(worker("ordering", &work, None).with_counter("recomputations", work.clone()))
        .child(worker("plain", &Arc::new(AtomicU64::new(0)), None))
        .child(
            worker("two", &Arc::new(AtomicU64::new(0)), None).with_counter("b", idle.clone()).with_counter("a", idle),
        );
    let tree = Arc::new(tree(spec));
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let dir = temp_dir("counters");
    let socket = socket_path(Some(&dir), "glide", "v");
    let _server = ControlServer::bind(&socket, tree.clone()).unwrap();
    let h = tree.registry().handle::<LoadMsg>("ordering").unwrap();

    for _ in 0..3 {
        h.send(LoadMsg::Work).unwrap();
    }
    assert_eq!(done(&h).await, 3);
    let line = raw_status(socket.clone()).await;
    assert!(line.contains(r#""path":"v/ordering""#), "{line}");
    assert!(line.contains(r#""mailbox_depth":0,"counters":{"recomputations":3}"#), "{line}");
    assert!(line.contains(r#""counters":{"a":7,"b":7}"#), "{line}");
    let plain = status_over(socket.clone(), "v/plain").await;
    assert!(plain.counters.is_empty());

    tree.kill("ordering").unwrap();
    started(&mut events, "v/ordering", 2).await;
    h.send(LoadMsg::Work).unwrap();
    h.send(LoadMsg::Work).unwrap();
    assert_eq!(done(&h).await, 2, "a fresh incarnation");
    let st = status_over(socket.clone(), "v/ordering").await;
    assert_eq!((st.incarnation, st.counters.get("recomputations").copied()), (2, Some(5)));

    tree.shutdown().await.unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
