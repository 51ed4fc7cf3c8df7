//! The shell adds nothing to its node: under tokio's paused clock, the live tracking actor's
//! outputs (each with the vehicle clock's time) are exactly what the bare node gives for the
//! same inputs at the same times, bit for bit.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_messages::local::{Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_tracking::actor::{TrackingActor, TrackingArgs, TrackingMsg};
use glide_tracking::node::{TrackingNode, TrackingOut};
use glide_tracking::TrackingConfig;
use ractor::Actor;

#[tokio::test(start_paused = true)]
async fn the_live_shell_reproduces_its_node_bit_for_bit() {
    let config = TrackingConfig { rate_hz: 100.0, ..Default::default() };
    let ugv = UgvParams::default();
    let outputs: Arc<Mutex<Vec<(u64, TrackingOut)>>> = Arc::default();
    let (commands, arrivals) = (outputs.clone(), outputs.clone());
    let args = TrackingArgs {
        config: config.clone(),
        ugv: ugv.clone(),
        commands: Arc::new(move |c| commands.lock().unwrap().push((monotonic_us(), TrackingOut::Command(c)))),
        arrivals: Arc::new(move |a| arrivals.lock().unwrap().push((monotonic_us(), TrackingOut::Arrival(a)))),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, TrackingActor, args).await.expect("spawn");
    let t0 = monotonic_us();
    // A straight plan, and poses along it, at instants between the 10 ms ticks.
    let plan = Plan {
        seq: 1,
        stamp_us: 0,
        target: Point2::new(6.0, 0.0),
        goal: Point2::new(6.0, 0.0),
        status: PlanStatus::ReachesGoal,
        poses: (0..=12).map(|i| Pose2::new(0.5 * f64::from(i), 0.0, 0.0)).collect(),
    };
    let mut script = vec![(5_000, TrackingMsg::Plan(plan))];
    for k in 0..150u64 {
        let x = (0.02 * k as f64).min(6.0);
        script.push((7_000 + 20_000 * k, TrackingMsg::Pose(Pose2::new(x, 0.0, 0.0), 1.0)));
    }
    let mut inputs = Vec::new();
    for (offset_us, msg) in script {
        tokio::time::sleep_until(tokio::time::Instant::now() + Duration::from_micros(t0 + offset_us - monotonic_us()))
            .await;
        inputs.push((monotonic_us(), msg.clone()));
        actor.cast(msg).unwrap();
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    actor.stop(None);
    handle.await.unwrap();
    let live = outputs.lock().unwrap().clone();

    // The ticks are the instants of the live commands (one per tick); replay the inputs and
    // those ticks, in time order, through a fresh node.
    let mut events: Vec<(u64, TrackingMsg)> = inputs;
    for (t, out) in &live {
        if matches!(out, TrackingOut::Command(_)) {
            events.push((*t, TrackingMsg::Tick));
        }
    }
    assert!(
        events.iter().all(|(t, m)| !matches!(m, TrackingMsg::Tick) || (t - t0).is_multiple_of(10_000)),
        "ticks at k x 10 ms"
    );
    events.sort_by_key(|(t, _)| *t);
    let mut node = TrackingNode::new(config, &ugv);
    let mut replayed = Vec::new();
    for (t, msg) in events {
        node.handle(t, msg, &mut |o| replayed.push((t, o)));
    }
    assert!(live.len() > 250, "the shell ran: {} outputs", live.len());
    assert!(live.iter().any(|(_, o)| matches!(o, TrackingOut::Command(c) if c.target_speed_mps > 0.1)), "it drove");
    assert_eq!(replayed, live);
}
