//! The actor shell steps the core on its timer and delivers commands and the arrival.

use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use glide_messages::local::{Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_runtime::config::UgvParams;
use glide_tracking::actor::{TrackingActor, TrackingArgs, TrackingMsg};
use glide_tracking::TrackingConfig;
use ractor::Actor;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_flow_and_an_arrival_is_reported() {
    let (cmd_tx, cmd_rx) = mpsc::channel();
    let (arr_tx, arr_rx) = mpsc::channel();
    let cmd_tx = std::sync::Mutex::new(cmd_tx);
    let arr_tx = std::sync::Mutex::new(arr_tx);
    let args = TrackingArgs {
        config: TrackingConfig { rate_hz: 100.0, ..Default::default() },
        ugv: UgvParams::default(),
        commands: Arc::new(move |c| {
            let _ = cmd_tx.lock().unwrap().send(c);
        }),
        arrivals: Arc::new(move |a| {
            let _ = arr_tx.lock().unwrap().send(a);
        }),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, TrackingActor, args).await.expect("spawn");
    let deadline = Duration::from_secs(10);

    // No pose yet: the controller brakes.
    let first = tokio::task::spawn_blocking({
        let rx = cmd_rx;
        move || {
            let c = rx.recv_timeout(deadline).expect("a command");
            (c, rx)
        }
    })
    .await
    .unwrap();
    let (c, cmd_rx) = first;
    assert_eq!(c.target_speed_mps, 0.0);
    assert!(c.brake > 0.0);

    // A plan and a pose on it: the vehicle is told to move.
    let poses = (0..=100).map(|k| Pose2::new(k as f64 * 0.5, 0.0, 0.0)).collect();
    let plan = Plan {
        seq: 1,
        stamp_us: 0,
        target: Point2::new(50.0, 0.0),
        goal: Point2::new(50.0, 0.0),
        status: PlanStatus::ReachesGoal,
        poses,
    };
    actor.cast(TrackingMsg::Plan(plan)).unwrap();
    actor.cast(TrackingMsg::Pose(Pose2::new(0.0, 0.0, 0.0), 0.0)).unwrap();
    let (moving, cmd_rx) = tokio::task::spawn_blocking(move || {
        let found = (0..1000).find_map(|_| cmd_rx.recv_timeout(deadline).ok().filter(|c| c.target_speed_mps > 0.0));
        (found, cmd_rx)
    })
    .await
    .unwrap();
    assert!(moving.is_some_and(|c| c.is_finite() && c.target_speed_mps <= 2.0), "{moving:?}");

    // At the goal: one arrival.
    actor.cast(TrackingMsg::Pose(Pose2::new(49.5, 0.0, 0.0), 0.5)).unwrap();
    let arrival = tokio::task::spawn_blocking(move || arr_rx.recv_timeout(deadline)).await.unwrap().expect("arrival");
    assert_eq!(arrival.plan_seq, 1);
    drop(cmd_rx);
    actor.stop(None);
    handle.await.unwrap();
}
