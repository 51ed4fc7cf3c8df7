//! The shell adds nothing to its node: under tokio's paused clock, the orders the live
//! ordering actor hands its sink (each with the vehicle clock's time) and its recomputation
//! count are exactly what the bare node gives for the same inputs at the same times.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_ordering::actor::{OrderingActor, OrderingArgs};
use glide_ordering::node::{OrderUpdate, OrderingNode};
use glide_ordering::OrderingConfig;
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use ractor::Actor;

mod support;

#[tokio::test(start_paused = true)]
async fn the_live_shell_reproduces_its_node_bit_for_bit() {
    let outputs: Arc<Mutex<Vec<(u64, OrderUpdate)>>> = Arc::default();
    let sink_outputs = outputs.clone();
    let recomputations = Arc::new(AtomicU64::new(0));
    let args = OrderingArgs {
        config: OrderingConfig::default(),
        ugv: UgvParams::default(),
        sink: Arc::new(move |o| sink_outputs.lock().unwrap().push((monotonic_us(), o))),
        recomputations: recomputations.clone(),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, OrderingActor, args).await.expect("spawn");
    let t0 = monotonic_us();
    let mut inputs = Vec::new();
    for (offset_us, msg) in support::script() {
        tokio::time::sleep(Duration::from_micros((t0 + offset_us).saturating_sub(monotonic_us()))).await;
        inputs.push((monotonic_us(), msg.clone()));
        actor.cast(msg).unwrap();
    }
    actor.drain().unwrap();
    handle.await.unwrap();
    let live = outputs.lock().unwrap().clone();

    let mut node = OrderingNode::new(OrderingConfig::default(), &UgvParams::default());
    let mut replayed = Vec::new();
    for (t, msg) in inputs {
        node.handle(t, msg, &mut |o| replayed.push((t, o)));
    }
    assert!(live.len() >= 3, "the script changes the order: {}", live.len());
    assert_eq!(replayed, live);
    assert_eq!(recomputations.load(Ordering::Relaxed), node.recomputations());
}
