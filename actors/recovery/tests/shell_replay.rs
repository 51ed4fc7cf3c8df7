//! The shell adds nothing to its node: under tokio's paused clock, what the live recovery
//! actor hands its sink and sends over the link (each with the vehicle clock's time) is
//! exactly what the bare node gives for the same inputs at the same times, bit for bit.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::{Pose2, VehicleId};
use glide_recovery::actor::{RecoveryActor, RecoveryArgs, RecoveryMsg};
use glide_recovery::node::{RecoveryNode, RecoveryOut};
use glide_recovery::RecoveryConfig;
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::link::{InProcessHub, Link};
use ractor::Actor;

#[tokio::test(start_paused = true)]
async fn the_live_shell_reproduces_its_node_bit_for_bit() {
    let config = RecoveryConfig { stop_hold_s: 0.5, back_off_distance_m: 1.0, ..Default::default() };
    let ugv = UgvParams::default();
    let hub = InProcessHub::new();
    let link = Arc::new(hub.endpoint(VehicleId(1)));
    let fleet = hub.endpoint(VehicleId(2));
    let mut requests = fleet.subscribe();
    let outputs: Arc<Mutex<Vec<(u64, RecoveryOut)>>> = Arc::default();
    let sink_outputs = outputs.clone();
    let args = RecoveryArgs {
        config: config.clone(),
        ugv: ugv.clone(),
        link,
        boot_epoch: 7,
        sink: Arc::new(move |answered, step| {
            sink_outputs.lock().unwrap().push((monotonic_us(), RecoveryOut::Step { answered, step }))
        }),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, RecoveryActor, args).await.expect("spawn");
    let t0 = monotonic_us();
    // A vehicle told to drive at 30 Hz that never moves: immobilised, then recovered.
    let drive = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };
    let mut script = vec![(1_000, RecoveryMsg::Pose(Pose2::new(3.0, 4.0, 0.0)))];
    script.push((2_000, RecoveryMsg::PlanStatus(PlanStatus::ReachesGoal)));
    for k in 0..400u64 {
        script.push((10_000 + 33_333 * k, RecoveryMsg::Command(drive)));
        if k % 3 == 0 {
            script.push((20_000 + 33_333 * k, RecoveryMsg::Clearance { ahead_m: 0.0, behind_m: 5.0 }));
        }
    }
    script.sort_by_key(|(t, _)| *t);
    let mut inputs = Vec::new();
    for (offset_us, msg) in script {
        tokio::time::sleep(Duration::from_micros(t0 + offset_us - monotonic_us())).await;
        inputs.push((monotonic_us(), msg.clone()));
        actor.cast(msg).unwrap();
    }
    actor.drain().unwrap();
    handle.await.unwrap();
    let mut live = outputs.lock().unwrap().clone();
    while let Some(d) = requests.try_recv() {
        // The request left on the link; it is emitted just before the step of its command.
        let at = live.iter().position(|(_, o)| matches!(o, RecoveryOut::Step { step, .. } if step.blocked.is_some()));
        let at = at.expect("a request comes with the immobilisation step");
        let t = live[at].0;
        live.insert(at, (t, RecoveryOut::Request(d.message)));
    }

    let mut node = RecoveryNode::new(config, &ugv, VehicleId(1), 7);
    let mut replayed = Vec::new();
    for (t, msg) in inputs {
        node.handle(t, msg, &mut |o| replayed.push((t, o)));
    }
    assert!(replayed.iter().any(|(_, o)| matches!(o, RecoveryOut::Request(_))), "the vehicle asked for help");
    assert!(replayed.iter().any(|(_, o)| matches!(o, RecoveryOut::Step { step, .. } if step.command.is_some())));
    assert_eq!(replayed, live);
}
