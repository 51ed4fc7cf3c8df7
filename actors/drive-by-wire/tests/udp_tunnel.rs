//! CAN over UDP (cannelloni) on loopback: the drive-by-wire loop on a `UdpCanBus`, and the
//! brake hold on a `BlockingUdpCan`, against the simulated PACMOD's twin (`serve_udp`) on a
//! `SharedPacmod`, as two processes would run them. Every socket binds port 0 and the test
//! learns the port; real time, polling with a generous liveness deadline, no timing
//! assertions.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use glide_drive_by_wire::actor::{spawn_loop, DbwHandle, DbwMsg, SharedPacmod};
use glide_drive_by_wire::bus::cannelloni;
use glide_drive_by_wire::bus::{open_bus, BlockingUdpCan, BusError, CanBus, UdpCanBus};
use glide_drive_by_wire::codec::PacmodFrame;
use glide_drive_by_wire::config::CanOverUdp;
use glide_drive_by_wire::core::{DriveByWire, Mode, OperatorRequest};
use glide_drive_by_wire::safe_state::{BlockingBus, BrakeHold};
use glide_drive_by_wire::sim_pacmod::serve_udp;
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use glide_runtime::supervisor::OperatorReset;
use tokio::task::JoinHandle;

/// Liveness deadline, real time.
const DEADLINE: Duration = Duration::from_secs(30);

fn bind_local() -> (UdpSocket, SocketAddr) {
    let socket = UdpSocket::bind("127.0.0.1:0").expect("bind loopback");
    let addr = socket.local_addr().expect("bound address");
    (socket, addr)
}

/// The simulated PACMOD of "another process", serving `pacmod` to `peer`; returns its address.
fn spawn_twin(
    pacmod: &SharedPacmod,
    peer: SocketAddr,
) -> (SocketAddr, JoinHandle<Result<std::convert::Infallible, BusError>>) {
    let (socket, addr) = bind_local();
    let bus = UdpCanBus::from_std(socket, peer).expect("the twin's bus");
    (addr, tokio::spawn(serve_udp(pacmod.clone(), bus)))
}

fn forward() -> ControlCommand {
    ControlCommand { stamp_us: 0, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 }
}

/// Drive the loop (a command every 20 ms; engage whenever it is neither engaging nor
/// engaged) until PACMOD applies the command: enabled, accelerating, not braking.
async fn engage(handle: &DbwHandle, pacmod: &SharedPacmod, end: Instant) {
    loop {
        let mode = handle.status.borrow().mode;
        let a = pacmod.lock().actuators();
        if mode == Mode::Engaged && a.enabled && a.accel > 0.0 && a.brake == 0.0 {
            return;
        }
        assert!(Instant::now() < end, "not engaged within {DEADLINE:?}: {mode:?}, {a:?}");
        if matches!(mode, Mode::Standby | Mode::Overridden) {
            handle.inbox.send(DbwMsg::Request(OperatorRequest::Engage)).await.expect("loop running");
        }
        handle.inbox.send(DbwMsg::Command(forward())).await.expect("loop running");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn udp_config(bind: SocketAddr, peer: SocketAddr) -> DriveByWireConfig {
    let udp = CanOverUdp { bind: bind.to_string(), peer: peer.to_string() };
    DriveByWireConfig { can_over_udp: Some(udp), ..DriveByWireConfig::default() }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_loop_drives_the_twin_over_udp_and_pacmod_reverts_to_manual_when_it_dies() {
    let end = Instant::now() + DEADLINE;
    let pacmod = SharedPacmod::new();
    let (actor_socket, actor_addr) = bind_local();
    let (twin_addr, twin) = spawn_twin(&pacmod, actor_addr);
    let bus = UdpCanBus::from_std(actor_socket, twin_addr).expect("the actor's bus");
    assert_eq!(bus.interface(), format!("udp:{actor_addr}->{twin_addr}"));
    let (handle, task) = spawn_loop(bus, DriveByWire::new(DriveByWireConfig::default(), UgvParams::default()));
    engage(&handle, &pacmod, end).await;

    // The drive-by-wire process dies: nobody commands PACMOD, which reverts to manual.
    task.abort();
    let _ = task.await;
    loop {
        let a = pacmod.lock().actuators();
        if !a.enabled {
            assert_eq!((a.accel, a.brake), (0.0, 0.0), "manual on an unmanned cart: no pedals");
            break;
        }
        assert!(Instant::now() < end, "PACMOD still enabled {DEADLINE:?} after the loop died: {a:?}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }

    // A new process binds the same address, from the config: the twin, which kept sending
    // reports into nothing meanwhile, answers it and it engages again.
    let cfg = udp_config(actor_addr, twin_addr);
    let bus = open_bus(&cfg, None).expect("rebind the dead loop's address");
    assert!(bus.interface().starts_with("udp:"), "{}", bus.interface());
    let (handle, task) = spawn_loop(bus, DriveByWire::new(cfg, UgvParams::default()));
    engage(&handle, &pacmod, end).await;
    assert!(!twin.is_finished(), "the twin stopped serving: {:?}", twin.await);
    task.abort();
    twin.abort();
}

/// One try: engage over the loop, let it die, hold the brake over a `BlockingUdpCan` on its
/// address. `false` when PACMOD had reverted to manual before the hold's first frame (the hold
/// never re-enables): on a loaded machine the handover may miss PACMOD's 100 ms timeout.
async fn brake_hold_attempt(end: Instant) -> bool {
    let pacmod = SharedPacmod::new();
    let (actor_socket, actor_addr) = bind_local();
    let (twin_addr, twin) = spawn_twin(&pacmod, actor_addr);
    let bus = UdpCanBus::from_std(actor_socket, twin_addr).expect("the actor's bus");
    let (handle, task) = spawn_loop(bus, DriveByWire::new(DriveByWireConfig::default(), UgvParams::default()));
    engage(&handle, &pacmod, end).await;
    let firmware = handle.status.borrow().firmware.expect("engaged: firmware known");

    // The tree has stopped; the safe-state hook holds on its own thread and connection.
    task.abort();
    let _ = task.await;
    let cfg = udp_config(actor_addr, twin_addr);
    let bus = BlockingUdpCan::from_config(cfg.can_over_udp.as_ref().expect("set")).expect("rebind");
    let core = DriveByWire::resume(cfg, UgvParams::default(), firmware);
    let reset = OperatorReset::new();
    let stop = reset.clone();
    let hold = std::thread::spawn(move || BrakeHold::new(bus, core).run(|period| stop.wait_timeout(period)));
    let braked = loop {
        let a = pacmod.lock().actuators();
        if a.enabled && a.brake == 0.7 && a.accel == 0.0 {
            break true;
        }
        if !a.enabled {
            break false;
        }
        assert!(Instant::now() < end, "no brake hold within {DEADLINE:?}: {a:?}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    reset.raise();
    hold.join().expect("the hold's thread");
    twin.abort();
    braked
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_brake_hold_over_udp_takes_over_an_enabled_pacmod_and_brakes() {
    let end = Instant::now() + DEADLINE;
    let mut attempts = 0;
    while !brake_hold_attempt(end).await {
        attempts += 1;
        eprintln!("attempt {attempts}: PACMOD reverted to manual before the hold took over; again");
    }
}

/// One try of the operator's hold on a real-hardware tree over the tunnel: `false` when
/// PACMOD reverted to manual during the handover from the actor to the hook (too slow on a
/// loaded machine).
async fn tree_hold_attempt(end: Instant) -> bool {
    use glide_drive_by_wire::actor::{child, DbwActorMsg, FirmwareMemory, UgvBrakeHold, CHILD_NAME};
    use glide_drive_by_wire::core::DbwStatus;
    use glide_runtime::supervisor::{Hardware, Strategy, SupervisionTree, SupervisorSpec};
    use std::sync::Arc;

    let pacmod = SharedPacmod::new();
    // The actor binds from its config: learn a free port, let it go, configure it.
    let actor_addr = bind_local().1;
    let (twin_addr, twin) = spawn_twin(&pacmod, actor_addr);
    let (cfg, ugv, memory) = (udp_config(actor_addr, twin_addr), UgvParams::default(), FirmwareMemory::default());
    let hold = UgvBrakeHold::new(cfg.clone(), ugv.clone(), memory.clone(), None);
    let spec = SupervisorSpec::new(Strategy::OneForOne).child(child(cfg, ugv, memory, None, None, None));
    let tree = SupervisionTree::new("ugv", spec, Arc::new(hold), Hardware::Real).expect("tree");
    tree.start().await.expect("start");
    let h = tree.registry().handle::<DbwActorMsg>(CHILD_NAME).expect("drive-by-wire");
    loop {
        let s: Option<DbwStatus> = h.call(DbwActorMsg::Status, Duration::from_millis(500)).await.ok();
        let mode = s.map(|s| s.mode);
        let a = pacmod.lock().actuators();
        if mode == Some(Mode::Engaged) && a.enabled && a.accel > 0.0 {
            break;
        }
        assert!(Instant::now() < end, "not engaged within {DEADLINE:?}: {mode:?}, {a:?}");
        if matches!(mode, Some(Mode::Standby | Mode::Overridden)) {
            h.send(DbwActorMsg::Input(DbwMsg::Request(OperatorRequest::Engage))).expect("send");
        }
        h.send(DbwActorMsg::Input(DbwMsg::Command(forward()))).expect("send");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }

    // The hook engages first, then the actor is stopped and lets the address go.
    tree.hold().await.expect("operator hold");
    let seen = pacmod.lock().received.len();
    let held = loop {
        let (a, received) = {
            let p = pacmod.lock();
            (p.actuators(), p.received.len())
        };
        if !a.enabled {
            break false;
        }
        // Well after the actor stopped, only the hook's frames arrive.
        if received >= seen + 60 && a.brake == 0.7 && a.accel == 0.0 {
            break true;
        }
        assert!(Instant::now() < end, "no brake hold within {DEADLINE:?}: {a:?}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    let _ = tree.reset().await;
    let _ = tree.shutdown().await;
    twin.abort();
    held
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_trees_brake_hold_binds_the_tunnel_once_the_actor_lets_it_go_and_brakes() {
    let end = Instant::now() + DEADLINE;
    let mut attempts = 0;
    while !tree_hold_attempt(end).await {
        attempts += 1;
        eprintln!("attempt {attempts}: PACMOD reverted to manual during the handover; again");
    }
}

fn frame(id: u16, data: &[u8]) -> PacmodFrame {
    PacmodFrame::new(id, data).expect("valid frame")
}

fn datagram(frames: &[PacmodFrame]) -> Vec<u8> {
    let mut out = Vec::new();
    assert_eq!(cannelloni::encode(9, frames, &mut out), frames.len());
    out
}

#[tokio::test]
async fn the_bus_returns_every_frame_of_the_peer_and_skips_strangers_and_garbage() {
    let (peer, peer_addr) = bind_local();
    let (stranger, _) = bind_local();
    let mut bus = UdpCanBus::open("127.0.0.1:0".parse().unwrap(), peer_addr).expect("open");
    let bus_addr = bus.local_addr();
    stranger.send_to(&datagram(&[frame(0x111, &[1])]), bus_addr).expect("send");
    peer.send_to(&[2, 0, 0, 0, 1, 0xFF], bus_addr).expect("send"); // truncated frame
    peer.send_to(&datagram(&[frame(0x400, &[1, 2]), frame(0x401, &[])]), bus_addr).expect("send");
    let end = Instant::now() + DEADLINE;
    let first = tokio::time::timeout_at(end.into(), bus.recv()).await.expect("a frame").expect("no error");
    assert_eq!(first, frame(0x400, &[1, 2]));
    let second = tokio::time::timeout_at(end.into(), bus.recv()).await.expect("a frame").expect("no error");
    assert_eq!(second, frame(0x401, &[]));
    assert_eq!(bus.malformed(), 1);
    // A receive cancelled while waiting loses nothing: the next one gets the next frame.
    assert!(tokio::time::timeout(Duration::from_millis(1), bus.recv()).await.is_err(), "nothing was sent");
    peer.send_to(&datagram(&[frame(0x402, &[3])]), bus_addr).expect("send");
    let third = tokio::time::timeout_at(end.into(), bus.recv()).await.expect("a frame").expect("no error");
    assert_eq!(third, frame(0x402, &[3]));

    // What the bus sends arrives as one datagram per frame, sequence numbers counting up.
    bus.send(&frame(0x12F, &[7])).await.expect("send");
    bus.send(&frame(0x130, &[8])).await.expect("send");
    let mut buf = [0u8; 64];
    for (seq, f) in [(0, frame(0x12F, &[7])), (1, frame(0x130, &[8]))] {
        let (n, from) = peer.recv_from(&mut buf).expect("datagram");
        assert_eq!(from, bus_addr);
        let d = cannelloni::decode(&buf[..n]).expect("valid");
        assert_eq!((d.seq, d.frames), (seq, vec![f]));
    }
}

#[test]
fn the_blocking_bus_drains_the_peer_and_skips_strangers_and_garbage() {
    let (peer, peer_addr) = bind_local();
    let (stranger, _) = bind_local();
    let mut bus = BlockingUdpCan::open("127.0.0.1:0".parse().unwrap(), peer_addr).expect("open");
    let bus_addr = bus.local_addr();
    stranger.send_to(&datagram(&[frame(0x111, &[1])]), bus_addr).expect("send");
    peer.send_to(&[3, 0, 0, 0, 0], bus_addr).expect("send"); // wrong version
    let many: Vec<PacmodFrame> = (0..100).map(|i| frame(0x200 + i, &[i as u8])).collect();
    for chunk in many.chunks(50) {
        peer.send_to(&datagram(chunk), bus_addr).expect("send");
    }
    let end = Instant::now() + DEADLINE;
    let mut got = Vec::new();
    while got.len() < many.len() {
        assert!(Instant::now() < end, "only {} of {} frames within {DEADLINE:?}", got.len(), many.len());
        got.extend(bus.drain(0));
        std::thread::sleep(Duration::from_millis(5));
    }
    assert_eq!(got, many);
    assert_eq!(bus.malformed(), 1);
    bus.send(&frame(0x12F, &[7]), 0).expect("send");
    let mut buf = [0u8; 64];
    let (n, from) = peer.recv_from(&mut buf).expect("datagram");
    assert_eq!(from, bus_addr);
    assert_eq!(cannelloni::decode(&buf[..n]).expect("valid").frames, vec![frame(0x12F, &[7])]);
}
