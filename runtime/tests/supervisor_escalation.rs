//! Restart intensity, backoff, start failures, escalation and the safe state.

mod support;

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::supervisor::{
    Backoff, ChildSpec, ChildState, Hardware, ResetError, RestartIntensity, RestartType, ShutdownError, Strategy,
    SupervisionTree, SupervisorSpec, TreeEvent, TreeMode,
};
use support::supervisor::*;

#[tokio::test(start_paused = true)]
async fn a_panicking_pre_start_is_retried_with_backoff() {
    let journal = Journal::default();
    let plan = StartPlan { panics_left: Arc::new(AtomicU32::new(2)), ..StartPlan::default() };
    let calls = plan.calls.clone();
    let spec = SupervisorSpec::new(Strategy::OneForOne).child(
        probe("cam", RestartType::Permanent, &journal, plan)
            .with_intensity(RestartIntensity { max_restarts: 3, period: Duration::from_secs(10) })
            .with_backoff(Backoff::exponential(Duration::from_millis(200), Duration::from_secs(1))),
    );
    let tree = SupervisionTree::new("uav", spec, Arc::new(RecordingHook::default()), Hardware::Simulated).unwrap();
    let t0 = tokio::time::Instant::now();
    tree.start().await.unwrap();
    // Two failed starts, waited out 200 ms then 400 ms (paused clock: exact, no real wait).
    assert!(t0.elapsed() >= Duration::from_millis(600));
    assert_eq!(calls.load(Ordering::SeqCst), 3);
    let st = tree.registry().status_of("cam").unwrap();
    assert_eq!((st.state, st.incarnation, st.restarts), (ChildState::Running, 1, 2));
    assert!(st.last_failure.unwrap().cause.contains("refuses to start"));
    assert_eq!(tree.mode(), TreeMode::Running);
}

#[tokio::test(start_paused = true)]
async fn a_failure_after_start_waits_for_its_backoff() {
    let journal = Journal::default();
    let spec = SupervisorSpec::new(Strategy::OneForOne).child(
        probe("map", RestartType::Permanent, &journal, StartPlan::default())
            .with_intensity(RestartIntensity { max_restarts: 5, period: Duration::from_secs(10) })
            .with_backoff(Backoff::exponential(Duration::from_millis(300), Duration::from_secs(1))),
    );
    let tree = SupervisionTree::new("ugv", spec, Arc::new(RecordingHook::default()), Hardware::Simulated).unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let h = tree.registry().handle::<ProbeMsg>("map").unwrap();
    h.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::Failed { .. })).await;
    let t_fail = tokio::time::Instant::now();
    h.send(ProbeMsg::Add(1)).unwrap();
    started(&mut events, "ugv/map", 2).await;
    assert!(t_fail.elapsed() >= Duration::from_millis(300));
    assert_eq!(h.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 1);
}

fn escalating_tree(hook: &RecordingHook, journal: &Journal) -> SupervisionTree {
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 1, period: Duration::from_secs(3600) })
        .child(probe("heartbeat", RestartType::Permanent, journal, StartPlan::default()))
        .child(probe("dbw", RestartType::Permanent, journal, StartPlan::default()));
    SupervisionTree::new("ugv", spec, Arc::new(hook.clone()), Hardware::Simulated).unwrap()
}

#[tokio::test]
async fn exceeding_the_root_intensity_engages_the_safe_state_once_and_holds() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let tree = escalating_tree(&hook, &journal);
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let dbw = tree.registry().handle::<ProbeMsg>("dbw").unwrap();
    dbw.send(ProbeMsg::Panic).unwrap();
    started(&mut events, "ugv/dbw", 2).await;
    journal.take();
    dbw.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::SafeStateEngaged { .. })).await;
    // The safe state comes first; then everything else is stopped, last started first.
    wait_for(&mut events, |e| matches!(e, TreeEvent::Escalated { supervisor, .. } if supervisor == "ugv")).await;
    assert_eq!(journal.take(), ["stop heartbeat"]);
    assert_eq!(tree.mode(), TreeMode::SafeState);
    // It keeps holding: the hook goes on ticking, and was engaged exactly once.
    let t = hook.ticks.load(Ordering::SeqCst);
    assert!(eventually(|| hook.ticks.load(Ordering::SeqCst) >= t + 3));
    assert_eq!(hook.engaged.load(Ordering::SeqCst), 1);
    assert_eq!(hook.released.load(Ordering::SeqCst), 0);
    // While held, the tree refuses to stop and messages are refused, not queued.
    assert_eq!(tree.shutdown().await, Err(ShutdownError::SafeStateHeld));
    assert!(dbw.send(ProbeMsg::Add(1)).is_err());
    assert_eq!(tree.registry().status_of("dbw").unwrap().state, ChildState::Escalated);
    // The operator resets: the hook returns, the tree starts afresh.
    tree.reset().await.unwrap();
    assert_eq!(hook.released.load(Ordering::SeqCst), 1);
    assert_eq!(tree.mode(), TreeMode::Running);
    assert_eq!(journal.take(), ["start heartbeat", "start dbw"]);
    assert_eq!(dbw.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 0);
    assert_eq!(hook.engaged.load(Ordering::SeqCst), 1);
    assert_eq!(tree.reset().await, Err(ResetError::NotHeld));
    tree.shutdown().await.unwrap();
    assert_eq!(tree.mode(), TreeMode::Stopped);
}

#[tokio::test]
async fn an_operator_hold_engages_the_safe_state_and_lets_the_process_stop() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let tree = escalating_tree(&hook, &journal);
    tree.start().await.unwrap();
    journal.take();
    tree.hold().await.unwrap();
    assert_eq!(tree.mode(), TreeMode::SafeState);
    assert!(eventually(|| hook.engaged.load(Ordering::SeqCst) == 1), "the hook runs on its own thread");
    assert_eq!(journal.take(), ["stop dbw", "stop heartbeat"], "every actor stopped, last started first");
    let t = hook.ticks.load(Ordering::SeqCst);
    assert!(eventually(|| hook.ticks.load(Ordering::SeqCst) >= t + 3), "the hook holds");
    // A second hold changes nothing; the operator's hold does not keep the process up.
    tree.hold().await.unwrap();
    assert_eq!(hook.engaged.load(Ordering::SeqCst), 1);
    tree.shutdown().await.unwrap();
    assert_eq!(tree.mode(), TreeMode::Stopped);
}

#[tokio::test]
async fn a_held_operator_hold_is_released_by_a_reset() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let tree = escalating_tree(&hook, &journal);
    tree.start().await.unwrap();
    tree.hold().await.unwrap();
    journal.take();
    tree.reset().await.unwrap();
    assert_eq!(hook.released.load(Ordering::SeqCst), 1);
    assert_eq!(tree.mode(), TreeMode::Running);
    assert_eq!(journal.take(), ["start heartbeat", "start dbw"]);
    tree.shutdown().await.unwrap();
}

#[tokio::test]
async fn a_nested_supervisor_escalates_to_its_parent() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let nav = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 0, period: Duration::from_secs(60) })
        .child(probe("planner", RestartType::Permanent, &journal, StartPlan::default()));
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 5, period: Duration::from_secs(60) })
        .child(probe("heartbeat", RestartType::Permanent, &journal, StartPlan::default()))
        .child(ChildSpec::supervisor("nav", nav))
        .child(probe("tracking", RestartType::Permanent, &journal, StartPlan::default()));
    let tree = SupervisionTree::new("ugv", spec, Arc::new(hook.clone()), Hardware::Simulated).unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    assert_eq!(journal.take(), ["start heartbeat", "start planner", "start tracking"]);
    assert_eq!(tree.registry().paths(), ["ugv", "ugv/heartbeat", "ugv/nav", "ugv/nav/planner", "ugv/tracking"]);
    let planner = tree.registry().handle::<ProbeMsg>("planner").unwrap();
    planner.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::Escalated { supervisor, .. } if supervisor == "ugv/nav")).await;
    started(&mut events, "ugv/nav/planner", 2).await;
    assert_eq!(tree.registry().status_of("ugv/nav").unwrap().restarts, 1);
    assert_eq!(tree.registry().status_of("tracking").unwrap().incarnation, 1);
    assert_eq!(planner.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 0);
    assert_eq!(hook.engaged.load(Ordering::SeqCst), 0);
    journal.take();
    tree.shutdown().await.unwrap();
    assert_eq!(journal.take(), ["stop tracking", "stop planner", "stop heartbeat"]);
}

/// `heartbeat`, `world` (runs through the safe state, as the simulated world does), `dbw`.
fn tree_with_a_world(hook: &RecordingHook, journal: &Journal) -> SupervisionTree {
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 1, period: Duration::from_secs(3600) })
        .child(probe("heartbeat", RestartType::Permanent, journal, StartPlan::default()))
        .child(probe("world", RestartType::Permanent, journal, StartPlan::default()).runs_through_safe_state())
        .child(probe("dbw", RestartType::Permanent, journal, StartPlan::default()));
    SupervisionTree::new("ugv", spec, Arc::new(hook.clone()), Hardware::Simulated).unwrap()
}

#[tokio::test]
async fn a_child_that_runs_through_the_safe_state_outlasts_a_hold_and_its_reset() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let tree = tree_with_a_world(&hook, &journal);
    tree.start().await.unwrap();
    journal.take();
    let world = tree.registry().handle::<ProbeMsg>("world").unwrap();
    world.send(ProbeMsg::Add(2)).unwrap();
    tree.hold().await.unwrap();
    assert_eq!(journal.take(), ["stop dbw", "stop heartbeat"], "the world is not stopped");
    assert!(eventually(|| hook.engaged.load(Ordering::SeqCst) == 1));
    // It goes on running and taking messages; the others refuse them.
    world.send(ProbeMsg::Add(3)).unwrap();
    assert_eq!(world.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 5);
    assert!(tree.registry().handle::<ProbeMsg>("dbw").unwrap().send(ProbeMsg::Add(1)).is_err());
    let st = tree.registry().status_of("world").unwrap();
    assert_eq!((st.state, st.incarnation), (ChildState::Running, 1));
    assert_eq!(tree.registry().status_of("dbw").unwrap().state, ChildState::Escalated);
    // The reset starts the others again around it, in order; the world keeps its state.
    tree.reset().await.unwrap();
    assert_eq!(journal.take(), ["start heartbeat", "start dbw"]);
    assert_eq!(world.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 5);
    assert_eq!(tree.registry().status_of("world").unwrap().incarnation, 1);
    // Shutdown stops it with the rest, in reverse order.
    tree.shutdown().await.unwrap();
    assert_eq!(journal.take(), ["stop dbw", "stop world", "stop heartbeat"]);
}

#[tokio::test]
async fn a_child_that_runs_through_the_safe_state_outlasts_an_escalation() {
    let (hook, journal) = (RecordingHook::default(), Journal::default());
    let tree = tree_with_a_world(&hook, &journal);
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let dbw = tree.registry().handle::<ProbeMsg>("dbw").unwrap();
    dbw.send(ProbeMsg::Panic).unwrap();
    started(&mut events, "ugv/dbw", 2).await;
    journal.take();
    dbw.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::Escalated { supervisor, .. } if supervisor == "ugv")).await;
    assert_eq!(journal.take(), ["stop heartbeat"]);
    let world = tree.registry().handle::<ProbeMsg>("world").unwrap();
    world.send(ProbeMsg::Add(7)).unwrap();
    assert_eq!(world.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 7);
    assert_eq!(tree.registry().status_of("world").unwrap().state, ChildState::Running);
    // A failure of the world while the safe state holds: it stays down until the reset.
    world.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::Stopped { path } if path == "ugv/world")).await;
    assert_eq!(tree.mode(), TreeMode::SafeState);
    tree.reset().await.unwrap();
    assert_eq!(journal.take(), ["start heartbeat", "start world", "start dbw"]);
    assert_eq!(world.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 0);
    tree.shutdown().await.unwrap();
}
