//! The actor shell on tokio's paused clock: deadman braking, frame spacing, safe state.

use std::time::Duration;

use glide_drive_by_wire::actor::{spawn_loop, DbwMsg};
use glide_drive_by_wire::codec::{Message, Pedal};
use glide_drive_by_wire::core::{Alarm, DriveByWire, HoldReason, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodBus, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use tokio::time::{sleep, Instant};

fn go(speed: f64) -> DbwMsg {
    DbwMsg::Command(ControlCommand { stamp_us: 0, target_speed_mps: speed, road_wheel_angle_rad: 0.05, brake: 0.0 })
}

fn brake_frames(received: &[(u64, Message)]) -> Vec<(u64, bool, f64)> {
    received
        .iter()
        .filter_map(|(t, m)| match m {
            Message::PedalCmd(c) if c.pedal == Pedal::Brake => Some((*t, c.flags.enable, c.ratio)),
            _ => None,
        })
        .collect()
}

#[tokio::test(start_paused = true)]
async fn silence_brings_deadman_braking_within_one_period_and_stays_enabled() {
    let cfg = DriveByWireConfig::default();
    let bus = SimPacmodBus::new(SimPacmod::new(SimPacmodScript::default()));
    let t0 = Instant::now();
    let pacmod = bus.pacmod();
    let (handle, _task) = spawn_loop(bus, DriveByWire::new(cfg.clone(), UgvParams::default()));

    sleep(Duration::from_millis(200)).await;
    handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.unwrap();
    for _ in 0..60 {
        handle.inbox.send(go(1.0)).await.unwrap();
        sleep(Duration::from_micros(33_333)).await;
    }
    assert_eq!(handle.status.borrow().mode, Mode::Engaged);
    assert!(pacmod.lock().unwrap().actuators().accel > 0.0, "the speed loop should be driving");
    let silence_us = t0.elapsed().as_micros() as u64;
    sleep(Duration::from_millis(900)).await;
    let end_us = t0.elapsed().as_micros() as u64;

    let received = pacmod.lock().unwrap().received.clone();
    let brakes = brake_frames(&received);
    let deadline = silence_us + cfg.deadman_ms * 1000 + cfg.period_us();
    let first = brakes
        .iter()
        .find(|(t, en, r)| *t > silence_us && *en && (*r - cfg.deadman_brake).abs() < 1e-9)
        .expect("no deadman brake frame");
    assert!(first.0 <= deadline, "deadman brake at {} µs, silence at {silence_us}, deadline {deadline}", first.0);
    assert!(first.0 >= silence_us + cfg.deadman_ms * 1000 - cfg.period_us(), "deadman fired early at {}", first.0);
    // From then on: braking, enabled, every period.
    let after: Vec<_> = brakes.iter().filter(|(t, _, _)| *t >= first.0).collect();
    let expected = ((end_us - first.0) / cfg.period_us()) as usize;
    assert!(after.len() >= expected, "brake frames stopped: {} of {expected}", after.len());
    assert!(after.iter().all(|(_, en, r)| *en && (*r - cfg.deadman_brake).abs() < 1e-9));
    for w in after.windows(2) {
        assert!(w[1].0 - w[0].0 <= cfg.period_us() + 5_000, "gap of {} µs between brake frames", w[1].0 - w[0].0);
    }
    let st = handle.status.borrow().clone();
    assert_eq!((st.mode, st.hold), (Mode::Engaged, Some(HoldReason::Deadman)));
    assert!(st.alarms.contains(&Alarm::DeadmanBraking));
    let sim = pacmod.lock().unwrap().actuators();
    assert!(sim.enabled && (sim.brake - 0.7).abs() < 1e-9 && sim.accel == 0.0);
}

#[tokio::test(start_paused = true)]
async fn frames_are_at_least_500_us_apart() {
    let bus =
        SimPacmodBus::new(SimPacmod::new(SimPacmodScript { supervisory_enable_required: true, ..Default::default() }));
    let pacmod = bus.pacmod();
    let (handle, _task) = spawn_loop(bus, DriveByWire::new(DriveByWireConfig::default(), UgvParams::default()));
    sleep(Duration::from_millis(100)).await;
    handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.unwrap();
    for _ in 0..30 {
        handle.inbox.send(go(1.0)).await.unwrap();
        sleep(Duration::from_micros(33_333)).await;
    }
    let received = pacmod.lock().unwrap().received.clone();
    assert!(received.len() > 100, "only {} frames", received.len());
    for w in received.windows(2) {
        assert!(w[1].0 - w[0].0 >= 500, "frames {} µs apart", w[1].0 - w[0].0);
    }
}

#[tokio::test(start_paused = true)]
async fn safe_state_brakes_and_holds_while_commands_keep_coming() {
    let bus = SimPacmodBus::new(SimPacmod::new(SimPacmodScript::default()));
    let t0 = Instant::now();
    let pacmod = bus.pacmod();
    let (handle, _task) = spawn_loop(bus, DriveByWire::new(DriveByWireConfig::default(), UgvParams::default()));
    sleep(Duration::from_millis(100)).await;
    handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.unwrap();
    for _ in 0..20 {
        handle.inbox.send(go(1.0)).await.unwrap();
        sleep(Duration::from_micros(33_333)).await;
    }
    handle.inbox.send(DbwMsg::SafeState(true)).await.unwrap();
    let from_us = t0.elapsed().as_micros() as u64 + 40_000;
    for _ in 0..60 {
        handle.inbox.send(go(1.0)).await.unwrap();
        sleep(Duration::from_micros(33_333)).await;
    }
    let received = pacmod.lock().unwrap().received.clone();
    let held: Vec<_> = brake_frames(&received).into_iter().filter(|(t, _, _)| *t >= from_us).collect();
    assert!(held.len() >= 55);
    assert!(held.iter().all(|(_, en, r)| *en && (*r - 0.7).abs() < 1e-9));
    assert_eq!(handle.status.borrow().hold, Some(HoldReason::SafeState));
}
