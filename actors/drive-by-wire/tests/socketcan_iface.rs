//! The real SocketCAN path, on a machine that has one: set `GLIDE_CAN_IFACE=vcan0` (see the
//! crate README for creating vcan0). Without it the test prints a line and returns.
//!
//! Two sockets on the interface: the actor's `SocketCanBus`, and a second one on which the
//! simulated PACMOD answers. Real time, generous deadlines.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_drive_by_wire::actor::{spawn_loop, DbwMsg};
use glide_drive_by_wire::bus::{CanBus, SocketCanBus};
use glide_drive_by_wire::codec::PacmodFrame;
use glide_drive_by_wire::core::{DriveByWire, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use tokio::time::Instant;

/// Serve `sim` on `bus`: apply every frame, send reports when due.
async fn serve(mut bus: SocketCanBus, sim: Arc<Mutex<SimPacmod>>) {
    let start = Instant::now();
    let mut tick = tokio::time::interval(Duration::from_millis(5));
    loop {
        tokio::select! {
            _ = tick.tick() => {
                let reports = sim.lock().unwrap().reports(start.elapsed().as_micros() as u64);
                for f in reports {
                    let _ = bus.send(&f.to_frame()).await;
                    tokio::time::sleep(Duration::from_micros(500)).await;
                }
            }
            r = bus.recv() => if let Ok(frame) = r {
                if let Ok(f) = PacmodFrame::from_frame(&frame) {
                    sim.lock().unwrap().handle_frame(&f, start.elapsed().as_micros() as u64);
                }
            },
        }
    }
}

#[tokio::test]
async fn engages_and_brakes_over_a_real_interface() {
    let Ok(iface) = std::env::var("GLIDE_CAN_IFACE") else {
        println!("skipped: set GLIDE_CAN_IFACE=vcan0 to run against a SocketCAN interface");
        return;
    };
    let actor_bus = SocketCanBus::open(&iface).expect("open the actor's socket");
    let peer_bus = SocketCanBus::open(&iface).expect("open the PACMOD peer's socket");
    let sim = Arc::new(Mutex::new(SimPacmod::new(SimPacmodScript::default())));
    tokio::spawn(serve(peer_bus, Arc::clone(&sim)));
    let cfg = DriveByWireConfig { interface: iface, ..DriveByWireConfig::default() };
    let (handle, _task) = spawn_loop(actor_bus, DriveByWire::new(cfg, UgvParams::default()));

    let cmd = ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 };
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut engage_sent = false;
    while !(handle.status.borrow().mode == Mode::Engaged && sim.lock().unwrap().actuators().enabled) {
        assert!(
            Instant::now() < deadline,
            "not engaged over {:?}: {:?}",
            handle.status.borrow().mode,
            sim.lock().unwrap().actuators()
        );
        if !engage_sent && handle.status.borrow().mode == Mode::Standby {
            handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.unwrap();
            engage_sent = true;
        }
        handle.inbox.send(DbwMsg::Command(cmd)).await.unwrap();
        tokio::time::sleep(Duration::from_millis(33)).await;
    }
    // Silence: the deadman brakes, PACMOD stays enabled.
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let a = sim.lock().unwrap().actuators();
        if a.enabled && (a.brake - 0.7).abs() < 1e-9 && a.accel == 0.0 {
            break;
        }
        assert!(Instant::now() < deadline, "no deadman braking: {a:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}
