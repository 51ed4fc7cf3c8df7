//! The actor shell sends one RecoveryRequest over the Link and answers every command to its
//! sink, the replan included.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glide_messages::local::ControlCommand;
use glide_messages::{MessageKind, Pose2, VehicleId};
use glide_recovery::actor::{RecoveryActor, RecoveryArgs, RecoveryMsg};
use glide_recovery::{RecoveryConfig, RecoveryStep};
use glide_runtime::config::UgvParams;
use glide_runtime::link::{InProcessHub, Link};
use ractor::Actor;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stuck_vehicle_asks_the_fleet_once_and_replans() {
    let hub = InProcessHub::new();
    let ugv_link = Arc::new(hub.endpoint(VehicleId(1)));
    let fleet = hub.endpoint(VehicleId(2));
    let mut inbox = fleet.subscribe();
    let steps: Arc<Mutex<Vec<(ControlCommand, RecoveryStep)>>> = Arc::default();
    let sink_steps = steps.clone();
    // A short window and no stop hold or back-off, so the test runs in well under a second.
    let config =
        RecoveryConfig { progress_window_s: 0.2, stop_hold_s: 0.0, back_off_distance_m: 0.0, ..Default::default() };
    let args = RecoveryArgs {
        config,
        ugv: UgvParams::default(),
        link: ugv_link,
        boot_epoch: 5,
        sink: Arc::new(move |c, s| sink_steps.lock().unwrap().push((c, s))),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, RecoveryActor, args).await.expect("spawn");
    actor.cast(RecoveryMsg::Pose(Pose2::new(3.0, 4.0, 0.0))).unwrap();
    let drive = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };

    // Command motion against a pose that never changes until the fleet hears of it.
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut sent = 0;
    let request = loop {
        actor.cast(RecoveryMsg::Command(drive)).unwrap();
        sent += 1;
        if let Ok(Some(d)) = tokio::time::timeout(Duration::from_millis(20), inbox.recv()).await {
            break d;
        }
        assert!(Instant::now() < deadline, "no RecoveryRequest within 10 s");
    };
    assert_eq!(request.from, VehicleId(1));
    assert_eq!(request.message.kind(), MessageKind::RecoveryRequest);

    // Still stuck: more local recoveries may follow, but no second request.
    for _ in 0..30 {
        actor.cast(RecoveryMsg::Command(drive)).unwrap();
        sent += 1;
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    // Process every queued command, then stop: nothing is left unchecked.
    actor.drain().unwrap();
    handle.await.unwrap();
    assert!(inbox.try_recv().is_none(), "exactly one request");
    let steps = steps.lock().unwrap();
    assert_eq!(steps.len(), sent, "every command is answered");
    assert!(steps.iter().all(|(c, _)| *c == drive), "each answer names the command it answered");
    assert!(steps.iter().any(|(_, s)| s.replan), "a replan was asked for");
    assert!(steps.iter().any(|(_, s)| s.blocked.is_some()));
    assert!(steps.iter().all(|(_, s)| s.request.is_none()), "the request went to the link, not the sink");
}
