//! The ractor actor: forwards inputs to the loop, answers status, fails when the bus closes
//! (so the supervisor restarts it).

use std::time::Duration;

use glide_drive_by_wire::actor::{DbwActorMsg, DbwMsg, DriveByWireActor, DriveByWireArgs};
use glide_drive_by_wire::bus::{open_bus, BusError, CanBus};
use glide_drive_by_wire::codec::PacmodFrame;
use glide_drive_by_wire::core::{DriveByWire, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use ractor::{call, Actor, ActorProcessingErr, ActorRef, SupervisionEvent};

#[tokio::test(start_paused = true)]
async fn actor_engages_through_its_mailbox_and_reports_status() {
    let cfg = DriveByWireConfig::default();
    let bus = open_bus(&cfg, Some(SimPacmod::new(SimPacmodScript::default()))).expect("simulated bus");
    let core = DriveByWire::new(cfg, UgvParams::default());
    let (actor, _join) = Actor::spawn(
        None,
        DriveByWireActor::default(),
        DriveByWireArgs { bus, core, memory: Default::default(), safe_state: None, alarms: None, modes: None },
    )
    .await
    .expect("spawn");
    tokio::time::sleep(Duration::from_millis(100)).await;
    actor.cast(DbwActorMsg::Input(DbwMsg::Request(OperatorRequest::Engage))).unwrap();
    let cmd = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };
    for _ in 0..10 {
        actor.cast(DbwActorMsg::Input(DbwMsg::Command(cmd))).unwrap();
        tokio::time::sleep(Duration::from_micros(33_333)).await;
    }
    let status = call!(actor, DbwActorMsg::Status).expect("status");
    assert_eq!(status.mode, Mode::Engaged);
    assert!(status.pacmod_enabled);
    actor.stop(None);
}

/// A bus that has gone away.
struct GoneBus;

impl CanBus for GoneBus {
    type Frame = PacmodFrame;
    fn interface(&self) -> &str {
        "gone0"
    }
    async fn send(&mut self, _frame: &PacmodFrame) -> Result<(), BusError> {
        Err(BusError::Closed)
    }
    async fn recv(&mut self) -> Result<PacmodFrame, BusError> {
        Err(BusError::Closed)
    }
}

/// Reports the first supervision event of its child.
struct Parent(tokio::sync::mpsc::UnboundedSender<String>);

impl Actor for Parent {
    type Msg = ();
    type State = ();
    type Arguments = ();
    async fn pre_start(&self, _: ActorRef<()>, _: ()) -> Result<(), ActorProcessingErr> {
        Ok(())
    }
    async fn handle_supervisor_evt(
        &self,
        _: ActorRef<()>,
        event: SupervisionEvent,
        _: &mut (),
    ) -> Result<(), ActorProcessingErr> {
        let what = match event {
            SupervisionEvent::ActorFailed(_, e) => format!("failed: {e}"),
            SupervisionEvent::ActorTerminated(..) => "terminated".to_owned(),
            _ => return Ok(()),
        };
        let _ = self.0.send(what);
        Ok(())
    }
}

#[tokio::test]
async fn actor_fails_when_its_bus_closes() {
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let (parent, _pj) = Actor::spawn(None, Parent(tx), ()).await.expect("parent");
    let core = DriveByWire::new(DriveByWireConfig::default(), UgvParams::default());
    let args =
        DriveByWireArgs { bus: GoneBus, core, memory: Default::default(), safe_state: None, alarms: None, modes: None };
    let (actor, _join) =
        Actor::spawn_linked(None, DriveByWireActor::default(), args, parent.get_cell()).await.expect("spawn");
    let event = tokio::time::timeout(Duration::from_secs(10), rx.recv()).await.expect("no supervision event");
    let event = event.expect("parent gone");
    assert!(event.starts_with("failed: drive-by-wire loop ended"), "{event}");
    drop(actor);
    parent.stop(None);
}

#[tokio::test(start_paused = true)]
async fn actor_brakes_once_the_tree_holds_its_safe_state() {
    use glide_drive_by_wire::core::HoldReason;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    let cfg = DriveByWireConfig::default();
    let bus = open_bus(&cfg, Some(SimPacmod::new(SimPacmodScript::default()))).expect("simulated bus");
    let core = DriveByWire::new(cfg, UgvParams::default());
    let held = Arc::new(AtomicBool::new(false));
    let probe = held.clone();
    let args = DriveByWireArgs {
        bus,
        core,
        memory: Default::default(),
        safe_state: Some(Arc::new(move || probe.load(Ordering::SeqCst))),
        alarms: None,
        modes: None,
    };
    let (actor, _join) = Actor::spawn(None, DriveByWireActor::default(), args).await.expect("spawn");
    tokio::time::sleep(Duration::from_millis(100)).await;
    actor.cast(DbwActorMsg::Input(DbwMsg::Request(OperatorRequest::Engage))).unwrap();
    let cmd = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };
    let drive = |n: usize| {
        let actor = actor.clone();
        async move {
            for _ in 0..n {
                actor.cast(DbwActorMsg::Input(DbwMsg::Command(cmd))).unwrap();
                tokio::time::sleep(Duration::from_micros(33_333)).await;
            }
        }
    };
    drive(10).await;
    let status = call!(actor, DbwActorMsg::Status).expect("status");
    assert_eq!(status.mode, Mode::Engaged);
    assert_ne!(status.hold, Some(HoldReason::SafeState));
    // The tree escalates; commands keep arriving (the tracking actor is not stopped yet).
    held.store(true, Ordering::SeqCst);
    drive(3).await;
    let status = call!(actor, DbwActorMsg::Status).expect("status");
    assert_eq!(status.hold, Some(HoldReason::SafeState), "{status:?}");
    assert!(status.pacmod_enabled, "braking, not disabling: {status:?}");
    actor.stop(None);
}

#[tokio::test(start_paused = true)]
async fn core_alarms_appear_on_the_tree_board_and_clear() {
    use glide_drive_by_wire::actor::alarm_key;
    use glide_drive_by_wire::core::Alarm;
    use glide_runtime::supervisor::{AlarmBoard, Severity};

    assert_eq!(alarm_key(Alarm::DeadmanBraking), "drive-by-wire/deadman-braking");
    let cfg = DriveByWireConfig::default();
    let bus = open_bus(&cfg, Some(SimPacmod::new(SimPacmodScript::default()))).expect("simulated bus");
    let core = DriveByWire::new(cfg, UgvParams::default());
    let board = AlarmBoard::new();
    let args = DriveByWireArgs {
        bus,
        core,
        memory: Default::default(),
        safe_state: None,
        alarms: Some(board.clone()),
        modes: None,
    };
    let (actor, _join) = Actor::spawn(None, DriveByWireActor::default(), args).await.expect("spawn");
    tokio::time::sleep(Duration::from_millis(100)).await;
    actor.cast(DbwActorMsg::Input(DbwMsg::Request(OperatorRequest::Engage))).unwrap();
    let cmd = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };
    let keys = || board.snapshot().into_iter().map(|a| (a.key, a.severity)).collect::<Vec<_>>();
    for _ in 0..10 {
        actor.cast(DbwActorMsg::Input(DbwMsg::Command(cmd))).unwrap();
        tokio::time::sleep(Duration::from_micros(33_333)).await;
    }
    assert!(keys().is_empty(), "no alarm while commanded: {:?}", keys());
    // Silence upstream: the deadman brakes, and the operator sees why.
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert!(keys().contains(&("drive-by-wire/deadman-braking".to_owned(), Severity::Warning)), "{:?}", keys());
    for _ in 0..5 {
        actor.cast(DbwActorMsg::Input(DbwMsg::Command(cmd))).unwrap();
        tokio::time::sleep(Duration::from_micros(33_333)).await;
    }
    assert!(keys().is_empty(), "cleared once commands resume: {:?}", keys());
    actor.stop(None);
}
