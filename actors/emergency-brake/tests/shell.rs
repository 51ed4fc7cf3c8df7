//! The actor shell answers every command to its sink, raises `safety/emergency-brake` with
//! the reason while it brakes and an info line once it lets go, and counts for `glide
//! status`.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

use glide_emergency_brake::actor::{
    BrakeShellCounters, EmergencyBrakeActor, EmergencyBrakeArgs, EmergencyBrakeMsg, ALARM,
};
use glide_emergency_brake::{EmergencyBrakeConfig, ObstaclePoints};
use glide_messages::local::ControlCommand;
use glide_messages::{Point2, Pose2};
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{AlarmBoard, Severity};
use ractor::Actor;

fn drive() -> ControlCommand {
    ControlCommand { stamp_us: 0, target_speed_mps: 1.5, road_wheel_angle_rad: 0.0, brake: 0.0 }
}

fn cloud(points: Vec<Point2>) -> EmergencyBrakeMsg {
    EmergencyBrakeMsg::Obstacles(ObstaclePoints { captured_us: None, points, extent_m: 0.25 })
}

/// Run `msgs` through a fresh actor to the end; the commands it sent, the alarm board and
/// the counters.
async fn run(msgs: Vec<EmergencyBrakeMsg>) -> (Vec<ControlCommand>, AlarmBoard, BrakeShellCounters) {
    let sent: Arc<Mutex<Vec<ControlCommand>>> = Arc::default();
    let sink = sent.clone();
    let alarms = AlarmBoard::new();
    let counters = BrakeShellCounters::default();
    // A generous age: the test's wall clock never makes the evidence stale.
    let config = EmergencyBrakeConfig { clear_hold_s: 0.0, max_evidence_age_s: 10.0, ..Default::default() };
    let args = EmergencyBrakeArgs {
        config,
        ugv: UgvParams::default(),
        commands: Arc::new(move |c| sink.lock().unwrap().push(c)),
        alarms: alarms.clone(),
        counters: counters.clone(),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, EmergencyBrakeActor, args).await.expect("spawn");
    for m in msgs {
        actor.cast(m).unwrap();
    }
    actor.drain().unwrap();
    handle.await.unwrap();
    let sent = sent.lock().unwrap().clone();
    (sent, alarms, counters)
}

#[tokio::test]
async fn braking_raises_the_alarm_with_its_reason_and_letting_go_says_so() {
    let pose = |v| EmergencyBrakeMsg::Pose { pose: Pose2::new(10.0, 0.0, 0.0), speed_mps: v };
    let wall = vec![Point2::new(10.0 + 1.8 + 0.6, 0.0)];
    let (sent, alarms, counters) = run(vec![pose(1.5), cloud(wall.clone()), EmergencyBrakeMsg::Command(drive())]).await;
    assert_eq!(sent.len(), 1);
    assert_eq!((sent[0].target_speed_mps, sent[0].brake), (0.0, 1.0));
    let alarm = alarms.snapshot().into_iter().find(|a| a.key == ALARM).expect("raised");
    assert_eq!(alarm.severity, Severity::Warning);
    assert!(
        alarm.message.contains("braking: obstacle 0.35 m ahead") && alarm.message.contains("1.50 m/s"),
        "{}",
        alarm.message
    );
    assert_eq!(counters.engagements.load(Ordering::Relaxed), 1);

    // The obstacle gone and the vehicle stopped, the next command passes.
    let bad = EmergencyBrakeMsg::Obstacles(ObstaclePoints { captured_us: None, points: vec![], extent_m: f64::NAN });
    let msgs = vec![
        pose(1.5),
        cloud(wall),
        EmergencyBrakeMsg::Command(drive()),
        bad,
        cloud(vec![]),
        pose(0.0),
        EmergencyBrakeMsg::Command(drive()),
    ];
    let (sent, alarms, counters) = run(msgs).await;
    assert_eq!(sent, [ControlCommand { target_speed_mps: 0.0, brake: 1.0, ..drive() }, drive()]);
    let alarm = alarms.snapshot().into_iter().find(|a| a.key == ALARM).expect("kept as a record");
    assert_eq!(alarm.severity, Severity::Info);
    assert!(alarm.message.starts_with("released after"), "{}", alarm.message);
    let read = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed);
    assert_eq!(
        (read(&counters.commands), read(&counters.braked), read(&counters.engagements), read(&counters.rejected)),
        (2, 1, 1, 1)
    );
}
