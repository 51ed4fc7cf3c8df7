//! The shell adds nothing to its node: under tokio's paused clock, the tasks the live
//! scout-tasking actor sends over the link are exactly what the bare node gives for the same
//! inputs and its ticks (every `period_us` from its start) at the same times.

use std::sync::Arc;
use std::time::Duration;

use glide_messages::local::{Plan, PlanStatus};
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};
use glide_runtime::clock::monotonic_us;
use glide_runtime::link::{InProcessHub, Link};
use glide_scout_tasking::actor::{ScoutTaskingActor, ScoutTaskingArgs, ScoutTaskingMsg};
use glide_scout_tasking::node::ScoutTaskingNode;
use glide_scout_tasking::ScoutTaskingConfig;
use ractor::Actor;

#[tokio::test(start_paused = true)]
async fn the_live_shell_reproduces_its_node_bit_for_bit() {
    let config = ScoutTaskingConfig::default();
    let hub = InProcessHub::new();
    let link = Arc::new(hub.endpoint(VehicleId(1)));
    let scout = hub.endpoint(VehicleId(3));
    let mut tasks = scout.subscribe();
    let args = ScoutTaskingArgs { config: config.clone(), link, scout: VehicleId(3), boot_epoch: 4, tap: None };
    let (actor, handle) = Actor::spawn(None, ScoutTaskingActor, args).await.expect("spawn");
    let t0 = monotonic_us();
    let plan = Plan {
        seq: 1,
        stamp_us: 0,
        target: Point2::new(60.0, 0.0),
        goal: Point2::new(60.0, 0.0),
        status: PlanStatus::ReachesGoal,
        poses: (0..=120).map(|i| Pose2::new(0.5 * f64::from(i), 0.0, 0.0)).collect(),
    };
    let mut script =
        vec![(3_000, ScoutTaskingMsg::Plan(plan)), (4_000, ScoutTaskingMsg::Order(Some(Point2::new(60.0, 0.0)), None))];
    for k in 0..100u64 {
        script.push((5_000 + 50_000 * k, ScoutTaskingMsg::Pose(Pose2::new(0.1 * k as f64, 0.0, 0.0), 2.0)));
    }
    let mut inputs = Vec::new();
    for (offset_us, msg) in script {
        tokio::time::sleep(Duration::from_micros(t0 + offset_us - monotonic_us())).await;
        inputs.push((monotonic_us(), msg.clone()));
        actor.cast(msg).unwrap();
    }
    let end = monotonic_us();
    actor.stop(None);
    handle.await.unwrap();
    let mut live = Vec::new();
    while let Some(d) = tasks.try_recv() {
        live.push(d.message);
    }

    let mut node = ScoutTaskingNode::new(config, VehicleId(1), 4, VehicleId(3));
    let period = node.period_us();
    let mut events = inputs;
    events.extend((1..).map(|k| t0 + k * period).take_while(|t| *t <= end).map(|t| (t, ScoutTaskingMsg::Tick)));
    events.sort_by_key(|(t, _)| *t);
    let mut replayed: Vec<WireMessage> = Vec::new();
    for (t, msg) in events {
        node.handle(t, msg, &mut |m| replayed.push(m));
    }
    assert!(live.len() >= 8, "tasks sent: {}", live.len());
    assert_eq!(replayed, live);
}
