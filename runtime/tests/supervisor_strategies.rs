//! Restart strategies: the right children restart, in the right order, and the others keep
//! their state.

mod support;

use std::sync::Arc;
use std::time::Duration;

use glide_runtime::supervisor::{
    Backoff, ChildState, Hardware, RestartIntensity, RestartType, Strategy, SupervisionTree, SupervisorSpec,
};
use support::supervisor::*;

fn spec(strategy: Strategy, journal: &Journal) -> SupervisorSpec {
    SupervisorSpec::new(strategy)
        .with_intensity(RestartIntensity { max_restarts: 10, period: Duration::from_secs(60) })
        .with_backoff(Backoff::NONE)
        .child(probe("a", RestartType::Permanent, journal, StartPlan::default()))
        .child(probe("b", RestartType::Permanent, journal, StartPlan::default()))
        .child(probe("c", RestartType::Permanent, journal, StartPlan::default()))
}

async fn get(tree: &SupervisionTree, name: &str) -> u64 {
    let h = tree.registry().handle::<ProbeMsg>(name).unwrap();
    h.call(ProbeMsg::Get, DEADLINE).await.unwrap()
}

#[tokio::test]
async fn one_for_one_restarts_only_the_failed_child_and_siblings_keep_state() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "ugv",
        spec(Strategy::OneForOne, &journal),
        Arc::new(RecordingHook::default()),
        Hardware::Simulated,
    )
    .unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    assert_eq!(journal.take(), ["start a", "start b", "start c"]);
    for name in ["a", "b", "c"] {
        tree.registry().handle::<ProbeMsg>(name).unwrap().send(ProbeMsg::Add(5)).unwrap();
    }
    assert_eq!(get(&tree, "a").await, 5);
    tree.registry().handle::<ProbeMsg>("b").unwrap().send(ProbeMsg::Panic).unwrap();
    started(&mut events, "ugv/b", 2).await;
    assert_eq!(journal.take(), ["start b"]);
    assert_eq!((get(&tree, "a").await, get(&tree, "b").await, get(&tree, "c").await), (5, 0, 5));
    let st = tree.registry().status_of("ugv/b").unwrap();
    assert_eq!((st.state, st.incarnation, st.restarts), (ChildState::Running, 2, 1));
    assert!(st.last_failure.unwrap().cause.contains("told to panic"));
    assert_eq!(tree.registry().status_of("a").unwrap().incarnation, 1);
    tree.shutdown().await.unwrap();
    assert_eq!(journal.take(), ["stop c", "stop b", "stop a"]);
}

#[tokio::test]
async fn one_for_all_stops_the_others_in_reverse_then_starts_all_in_order() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "ugv",
        spec(Strategy::OneForAll, &journal),
        Arc::new(RecordingHook::default()),
        Hardware::Simulated,
    )
    .unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    journal.take();
    tree.registry().handle::<ProbeMsg>("a").unwrap().send(ProbeMsg::Add(3)).unwrap();
    // An error return is a failure just like a panic.
    tree.registry().handle::<ProbeMsg>("b").unwrap().send(ProbeMsg::Fail).unwrap();
    started(&mut events, "ugv/c", 2).await;
    assert_eq!(journal.take(), ["stop c", "stop a", "start a", "start b", "start c"]);
    assert_eq!(get(&tree, "a").await, 0);
    for name in ["a", "b", "c"] {
        let st = tree.registry().status_of(name).unwrap();
        assert_eq!((st.incarnation, st.restarts), (2, 1), "{name}");
    }
}

#[tokio::test]
async fn rest_for_one_restarts_the_failed_child_and_those_after_it() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "ugv",
        spec(Strategy::RestForOne, &journal),
        Arc::new(RecordingHook::default()),
        Hardware::Simulated,
    )
    .unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    journal.take();
    tree.registry().handle::<ProbeMsg>("a").unwrap().send(ProbeMsg::Add(3)).unwrap();
    tree.registry().handle::<ProbeMsg>("b").unwrap().send(ProbeMsg::Panic).unwrap();
    started(&mut events, "ugv/c", 2).await;
    assert_eq!(journal.take(), ["stop c", "start b", "start c"]);
    assert_eq!(get(&tree, "a").await, 3);
    assert_eq!(tree.registry().status_of("a").unwrap().incarnation, 1);
    assert_eq!(tree.registry().status_of("c").unwrap().incarnation, 2);
}

#[tokio::test]
async fn restart_types_decide_who_comes_back() {
    let journal = Journal::default();
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 10, period: Duration::from_secs(60) })
        .child(probe("transient", RestartType::Transient, &journal, StartPlan::default()))
        .child(probe("temporary", RestartType::Temporary, &journal, StartPlan::default()))
        .child(probe("last", RestartType::Permanent, &journal, StartPlan::default()));
    let tree = SupervisionTree::new("t", spec, Arc::new(RecordingHook::default()), Hardware::Real).unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let transient = tree.registry().handle::<ProbeMsg>("transient").unwrap();
    let temporary = tree.registry().handle::<ProbeMsg>("temporary").unwrap();
    transient.send(ProbeMsg::Panic).unwrap();
    started(&mut events, "t/transient", 2).await;
    temporary.send(ProbeMsg::Panic).unwrap();
    wait_for(
        &mut events,
        |e| matches!(e, glide_runtime::supervisor::TreeEvent::Stopped { path } if path == "t/temporary"),
    )
    .await;
    assert_eq!(tree.registry().status_of("temporary").unwrap().state, ChildState::Stopped);
    // A temporary child is gone for good: its handle refuses, returning the message.
    assert!(matches!(temporary.send(ProbeMsg::Add(1)), Err(glide_runtime::supervisor::SendError::Stopped(_))));
    // A transient child that stops normally is not restarted.
    transient.actor_ref().unwrap().stop(None);
    wait_for(
        &mut events,
        |e| matches!(e, glide_runtime::supervisor::TreeEvent::Stopped { path } if path == "t/transient"),
    )
    .await;
    assert_eq!(tree.registry().status_of("transient").unwrap().incarnation, 2);
}

#[tokio::test]
async fn fault_injection_is_a_failure() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "ugv",
        spec(Strategy::OneForOne, &journal),
        Arc::new(RecordingHook::default()),
        Hardware::Simulated,
    )
    .unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    tree.kill("ugv/b").unwrap();
    started(&mut events, "ugv/b", 2).await;
    let st = tree.registry().status_of("b").unwrap();
    assert_eq!(st.restarts, 1);
    assert!(st.last_failure.unwrap().cause.contains("fault injection"));
    assert!(matches!(tree.kill("ugv"), Err(glide_runtime::supervisor::KillError::Root(_))));
    assert!(tree.kill("nope").is_err());
}

#[tokio::test(start_paused = true)]
async fn a_wedged_child_is_killed_after_its_shutdown_timeout() {
    let journal = Journal::default();
    let wedged = StartPlan { hang_on_stop: true, ..StartPlan::default() };
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .child(probe("a", RestartType::Permanent, &journal, StartPlan::default()))
        .child(probe("b", RestartType::Permanent, &journal, wedged).with_shutdown_timeout(Duration::from_secs(2)));
    let tree = SupervisionTree::new("ugv", spec, Arc::new(RecordingHook::default()), Hardware::Real).unwrap();
    tree.start().await.unwrap();
    journal.take();
    let t0 = tokio::time::Instant::now();
    tree.shutdown().await.unwrap();
    // b's post_stop never returns: after 2 s it is killed and a is stopped after it.
    assert!(t0.elapsed() >= Duration::from_secs(2));
    assert_eq!(journal.take(), ["stop b", "stop a"]);
    assert_eq!(tree.registry().status_of("b").unwrap().state, ChildState::Stopped);
}
