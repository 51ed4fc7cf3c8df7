//! Stable handles: messages sent during a restart are delivered or refused, never silently
//! dropped; messages stranded in a dead mailbox are counted; trees do not collide.

mod support;

use std::sync::Arc;
use std::time::Duration;

use glide_runtime::supervisor::{
    Backoff, CallError, ChildState, Hardware, LookupError, RestartIntensity, RestartType, SendError, Strategy,
    SupervisionTree, SupervisorSpec, TreeEvent,
};
use support::supervisor::*;
use tokio::sync::Semaphore;

fn one(journal: &Journal, plan: StartPlan, buffer: usize) -> SupervisorSpec {
    SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 10, period: Duration::from_secs(60) })
        .with_buffer(buffer)
        .child(probe("p", RestartType::Permanent, journal, plan))
}

#[tokio::test]
async fn messages_sent_while_restarting_reach_the_new_incarnation_or_come_back() {
    let journal = Journal::default();
    let gate = Arc::new(Semaphore::new(0));
    let plan = StartPlan { gate: Some(gate.clone()), ..StartPlan::default() };
    let tree =
        SupervisionTree::new("v", one(&journal, plan, 2), Arc::new(RecordingHook::default()), Hardware::Real).unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let h = tree.registry().handle::<ProbeMsg>("p").unwrap();
    h.send(ProbeMsg::Panic).unwrap();
    wait_for(&mut events, |e| matches!(e, TreeEvent::Failed { .. })).await;
    // The second pre_start is held at the gate: this is the restart window.
    assert_eq!(tree.registry().status_of("p").unwrap().state, ChildState::Starting);
    h.send(ProbeMsg::Add(4)).unwrap();
    h.send(ProbeMsg::Add(3)).unwrap();
    assert_eq!(h.buffered(), 2);
    match h.send(ProbeMsg::Add(100)) {
        Err(SendError::Full(ProbeMsg::Add(100))) => {}
        other => panic!("expected the message back, got {:?}", other.map_err(|e| e.to_string())),
    }
    gate.add_permits(1);
    started(&mut events, "v/p", 2).await;
    // Buffered messages were flushed, in order, before this request.
    assert_eq!(h.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 7);
    let st = tree.registry().status_of("p").unwrap();
    assert_eq!((st.refused_messages, st.lost_messages), (1, 0));
}

#[tokio::test]
async fn messages_stranded_in_a_dead_mailbox_are_counted_lost() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "v",
        one(&journal, StartPlan::default(), 16),
        Arc::new(RecordingHook::default()),
        Hardware::Real,
    )
    .unwrap();
    let mut events = tree.subscribe();
    tree.start().await.unwrap();
    let h = tree.registry().handle::<ProbeMsg>("p").unwrap();
    let gate = Arc::new(Semaphore::new(0));
    h.send(ProbeMsg::BlockThenPanic(gate.clone())).unwrap();
    for _ in 0..3 {
        h.send(ProbeMsg::Add(1)).unwrap();
    }
    let (tx, rx) = ractor::concurrency::oneshot();
    h.send(ProbeMsg::Get(tx.into())).unwrap();
    gate.add_permits(1);
    started(&mut events, "v/p", 2).await;
    // The request died with the incarnation: its reply port was dropped, the caller knows.
    assert!(rx.await.is_err());
    assert_eq!(tree.registry().status_of("p").unwrap().lost_messages, 4);
    assert_eq!(h.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 0);
}

#[tokio::test]
async fn call_reports_a_request_lost_in_a_failure() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "v",
        one(&journal, StartPlan::default(), 16),
        Arc::new(RecordingHook::default()),
        Hardware::Real,
    )
    .unwrap();
    tree.start().await.unwrap();
    let h = tree.registry().handle::<ProbeMsg>("p").unwrap();
    let gate = Arc::new(Semaphore::new(0));
    h.send(ProbeMsg::BlockThenPanic(gate.clone())).unwrap();
    let mut call = Box::pin(h.call(ProbeMsg::Get, DEADLINE));
    // Poll the call once: its request is then in the blocked incarnation's mailbox.
    tokio::select! {
        biased;
        r = &mut call => panic!("answered by a blocked actor: {r:?}"),
        _ = std::future::ready(()) => {}
    }
    gate.add_permits(1);
    assert_eq!(call.await, Err(CallError::Dropped));
    assert_eq!(h.call(ProbeMsg::Get, DEADLINE).await, Ok(0));
}

#[tokio::test]
async fn two_trees_with_the_same_names_do_not_collide() {
    let (j1, j2) = (Journal::default(), Journal::default());
    let t1 = SupervisionTree::new(
        "ugv",
        one(&j1, StartPlan::default(), 8),
        Arc::new(RecordingHook::default()),
        Hardware::Real,
    )
    .unwrap();
    let t2 = SupervisionTree::new(
        "ugv",
        one(&j2, StartPlan::default(), 8),
        Arc::new(RecordingHook::default()),
        Hardware::Real,
    )
    .unwrap();
    let mut e1 = t1.subscribe();
    t1.start().await.unwrap();
    t2.start().await.unwrap();
    let (h1, h2) = (t1.registry().handle::<ProbeMsg>("p").unwrap(), t2.registry().handle::<ProbeMsg>("p").unwrap());
    h1.send(ProbeMsg::Add(9)).unwrap();
    h1.send(ProbeMsg::Panic).unwrap();
    started(&mut e1, "ugv/p", 2).await;
    h1.send(ProbeMsg::Add(2)).unwrap();
    h2.send(ProbeMsg::Add(5)).unwrap();
    assert_eq!(h1.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 2);
    assert_eq!(h2.call(ProbeMsg::Get, DEADLINE).await.unwrap(), 5);
    assert_eq!(t2.registry().status_of("p").unwrap().incarnation, 1);
}

#[tokio::test]
async fn lookups_are_typed_and_named() {
    let journal = Journal::default();
    let tree = SupervisionTree::new(
        "v",
        one(&journal, StartPlan::default(), 8),
        Arc::new(RecordingHook::default()),
        Hardware::Real,
    )
    .unwrap();
    assert!(tree.registry().handle::<ProbeMsg>("v/p").is_ok());
    assert!(matches!(tree.registry().handle::<u32>("p"), Err(LookupError::WrongType { .. })));
    assert!(matches!(tree.registry().handle::<ProbeMsg>("q"), Err(LookupError::NotFound(_))));
    assert_eq!(tree.registry().paths(), ["v", "v/p"]);
}
