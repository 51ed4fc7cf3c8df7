//! The bridge against an independent peer: a pymavlink script acting as PX4 over UDP
//! loopback (`px4_peer.py`, see its docstring for the trajectory it flies).

use std::io::{BufRead, BufReader, Read};
use std::os::unix::fs::PermissionsExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use glide_autopilot::actor::{AutopilotActor, AutopilotArgs, AutopilotHandle, AutopilotMsg, SentObserver};
use glide_autopilot::clock::monotonic_us;
use glide_autopilot::config::{AutopilotConfig, OffboardConfig, SigningSection};
use glide_autopilot::geodesy::FleetDatum;
use glide_autopilot::mavlink_common::{MavCmd, MavMessage};
use glide_autopilot::mission::build::{footprint_m, survey};
use glide_autopilot::mission::survey::lawnmower;
use glide_autopilot::mission::MissionConfig;
use glide_messages::wire::ScoutTask;
use glide_messages::{Area, Meta, Point2, VehicleId};
use glide_params::Datum;
use glide_runtime::supervisor::PanelBoard;
use nalgebra::{UnitQuaternion, Vector3};
use ractor::Actor;

/// Generous: the peer is a real process on a shared 2-core machine.
const DEADLINE: Duration = Duration::from_secs(20);

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("GLIDE_PYTHON") {
        return p.into();
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python");
    assert!(p.exists(), "{} is missing: run scripts/setup (or set GLIDE_PYTHON)", p.display());
    p
}

/// A free UDP port for the actor to bind, safe from a parallel test's `bind(0)` taking it
/// between this check and the actor's bind (see `glide_runtime::ports`).
fn free_udp_port() -> u16 {
    glide_runtime::ports::free_loopback_port().unwrap()
}

struct Peer {
    child: Child,
    offset_us: i64,
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn spawn_peer(port: u16, duration_s: f64, key_hex: Option<&str>) -> Peer {
    spawn_peer_with(port, duration_s, key_hex, &[])
}

/// [`spawn_peer`] with more of the script's options (`--decoys`, `--no-timesync`).
fn spawn_peer_with(port: u16, duration_s: f64, key_hex: Option<&str>, options: &[&str]) -> Peer {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/px4_peer.py");
    let mut cmd = Command::new(python());
    cmd.arg(script).arg("--port").arg(port.to_string()).arg("--duration").arg(duration_s.to_string());
    if let Some(k) = key_hex {
        cmd.arg("--key-hex").arg(k);
    }
    cmd.args(options);
    let mut child = cmd
        .env("MAVLINK20", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run the Python peer ({e}): run scripts/setup (or set GLIDE_PYTHON)"));
    let mut line = String::new();
    let stdout = child.stdout.as_mut().unwrap();
    // Byte-wise so nothing after the first line is buffered away from the summary read.
    let mut b = [0u8; 1];
    while stdout.read(&mut b).unwrap_or(0) == 1 && b[0] != b'\n' {
        line.push(b[0] as char);
    }
    let offset_us = line
        .strip_prefix("OFFSET_US ")
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("peer did not start (is pymavlink installed? run scripts/setup): {line:?}"));
    Peer { child, offset_us }
}

fn summary(mut peer: Peer) -> serde_json::Value {
    let stdout = peer.child.stdout.take().unwrap();
    let mut last = String::new();
    for l in BufReader::new(stdout).lines() {
        last = l.unwrap();
    }
    serde_json::from_str(&last).unwrap_or_else(|e| panic!("peer summary {last:?}: {e}"))
}

fn config(port: u16) -> AutopilotConfig {
    AutopilotConfig { connection: format!("udpin:127.0.0.1:{port}"), ..Default::default() }
}

async fn start(cfg: AutopilotConfig) -> (ractor::ActorRef<AutopilotMsg>, AutopilotHandle) {
    let (actor, handle, _) = start_with_panels(cfg).await;
    (actor, handle)
}

/// [`start`], every message the bridge sends shown to `sent`.
async fn start_observed(cfg: AutopilotConfig, sent: SentObserver) -> ractor::ActorRef<AutopilotMsg> {
    let handle = AutopilotHandle::new(cfg.clone(), &Datum::default()).unwrap();
    start_on(cfg, handle, Some(sent)).await.0
}

/// [`start`], with the panel board the actor publishes the vehicle's state on.
async fn start_with_panels(cfg: AutopilotConfig) -> (ractor::ActorRef<AutopilotMsg>, AutopilotHandle, PanelBoard) {
    let handle = AutopilotHandle::new(cfg.clone(), &Datum::default()).unwrap();
    start_on(cfg, handle, None).await
}

/// [`start_with_panels`] on a handle made (and given a mission) beforehand.
async fn start_on(
    cfg: AutopilotConfig,
    handle: AutopilotHandle,
    sent: Option<SentObserver>,
) -> (ractor::ActorRef<AutopilotMsg>, AutopilotHandle, PanelBoard) {
    let panels = PanelBoard::new();
    let args = AutopilotArgs {
        config: cfg,
        vehicle: VehicleId(3),
        handle: handle.clone(),
        alarms: None,
        panels: Some(panels.clone()),
        sent,
    };
    let (actor, _) = Actor::spawn(None, AutopilotActor, args).await.unwrap();
    (actor, handle, panels)
}

async fn wait_for(what: &str, mut ok: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !ok() {
        assert!(t0.elapsed() < DEADLINE, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The peer's trajectory (px4_peer.py), at PX4 seconds since its start.
fn expected_position(t: f64) -> Vector3<f64> {
    Vector3::new(10.0 + 2.0 * t, -5.0 + t, 15.0)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn telemetry_clock_and_position_match_the_peer() {
    let port = free_udp_port();
    let (actor, handle) = start(config(port)).await;
    let peer = spawn_peer(port, 6.0, None);
    wait_for("clock sync and 1 s of telemetry", || {
        let synced = handle.link_state().clock_offset_us.is_some();
        let span = handle.inspect(|c| c.telemetry().latest_stamps());
        synced
            && span.0.zip(span.1).is_some_and(|(a, g)| a.min(g) > monotonic_us().saturating_sub(4_000_000))
            && handle.pose_at(monotonic_us() - 1_000_000).is_ok()
    })
    .await;
    // Let the min-RTT filter see a few exchanges.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let link = handle.link_state();
    assert!(link.connected && link.system_id == Some(1), "{link:?}");
    let offset = link.clock_offset_us.unwrap();
    assert!((offset - peer.offset_us).abs() < 5_000, "offset {offset} µs vs the peer's {} µs", peer.offset_us);

    // Between samples (not on a 20 ms grid point) half a second ago.
    let t = monotonic_us() - 500_000 + 7_123;
    let pose = handle.pose_at(t).unwrap();
    let px4_s = (t as i64 + peer.offset_us) as f64 * 1e-6 - 10.0;
    let want = expected_position(px4_s);
    assert!((pose.position_enu_m - want).norm() < 0.05, "position {:?} vs {want:?}", pose.position_enu_m);
    // Independent of the bridge's quaternion algebra: the body axes in ENU.
    let (roll, pitch, yaw): (f64, f64, f64) = (0.1, 0.05, 0.2 * px4_s);
    let forward = Vector3::new(yaw.sin() * pitch.cos(), yaw.cos() * pitch.cos(), pitch.sin());
    let got_forward = pose.attitude * Vector3::x();
    assert!((got_forward - forward).norm() < 0.01, "forward {got_forward:?} vs {forward:?}");
    let ned = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
    let down_ned = ned * Vector3::z();
    let up_enu_want = -Vector3::new(down_ned.y, down_ned.x, -down_ned.z);
    assert!((pose.attitude * Vector3::z() - up_enu_want).norm() < 0.01);
    // The slant range along the tilted beam, brought back to the vertical: 15 m.
    assert!(pose.height_from_range);
    assert!((pose.height_above_ground_m - 15.0).abs() < 0.02, "{pose:?}");
    actor.stop(None);
    drop(peer);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_status_panel_carries_what_the_peer_sent() {
    let port = free_udp_port();
    let (actor, _handle, panels) = start_with_panels(config(port)).await;
    let peer = spawn_peer(port, 5.0, None);
    let panel = || panels.snapshot().get(glide_autopilot::actor::PANEL).cloned().unwrap_or_default();
    wait_for("a panel with clock sync, attitude, position and range", || {
        let p = panel();
        p["clock"] == "synced"
            && p["attitude_deg"].is_object()
            && p["position"].is_object()
            && p["distance_m"].is_number()
    })
    .await;
    let p = panel();
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    assert_eq!((&p["connected"], &p["system_id"], &p["lock"]), (&true.into(), &1.into(), &"configured".into()), "{p}");
    assert_eq!(
        (&p["vehicle_type"], &p["flight_mode"], &p["armed"]),
        (&"quadrotor".into(), &"POSCTL".into(), &false.into())
    );
    // The peer's constant roll 0.1 rad and pitch 0.05 rad, its 15 m height and range.
    assert!((f(&p["attitude_deg"]["roll"]) - 0.1f64.to_degrees()).abs() < 0.01, "{p}");
    assert!((f(&p["attitude_deg"]["pitch"]) - 0.05f64.to_degrees()).abs() < 0.01, "{p}");
    assert!((f(&p["position"]["relative_altitude_m"]) - 15.0).abs() < 0.002, "{p}");
    // The range sensor's raw reading: the slant along the tilted beam.
    let slant = 15.0 / (0.1f64.cos() * 0.05f64.cos());
    assert!((f(&p["distance_m"]) - slant).abs() < 0.01, "{p}");
    // On the peer's track: east = 10 + 2 t, north = -5 + t, up 15 (1e-7° is about 1 cm).
    let enu: Vec<f64> = p["position"]["enu_m"].as_array().unwrap().iter().map(f).collect();
    assert!((enu[1] + 5.0 - (enu[0] - 10.0) / 2.0).abs() < 0.05 && (enu[2] - 15.0).abs() < 0.05, "{enu:?}");
    assert!((f(&p["clock_offset_us"]) - peer.offset_us as f64).abs() < 5_000.0, "{p}");
    assert!(f(&p["clock_offset_age_s"]) < 5.0 && p["signing"]["rejected"] == 0, "{p}");
    actor.stop(None);
    drop(peer);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_a_ground_station_and_another_px4_heard_first_it_locks_onto_its_own() {
    let port = free_udp_port();
    let (actor, handle) = start(AutopilotConfig { target_system_id: 1, ..config(port) }).await;
    let peer = spawn_peer_with(port, 4.0, None, &["--decoys"]);
    wait_for("its own PX4 and the decoys' heartbeats", || {
        let l = handle.link_state();
        l.connected && l.frames_dropped.other_system >= 4
    })
    .await;
    let link = handle.link_state();
    assert_eq!((link.system_id, link.lock), (Some(1), Some(glide_autopilot::SystemLock::Configured)), "{link:?}");
    assert!(link.summary().contains("system 1 (configured)"), "{}", link.summary());
    actor.stop(None);
    drop(peer);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_peer_that_never_answers_timesync_gives_receive_time_telemetry_after_the_wait() {
    let port = free_udp_port();
    let (actor, handle) = start(AutopilotConfig { unsynced_wait_s: 1.0, ..config(port) }).await;
    let peer = spawn_peer_with(port, 6.0, None, &["--no-timesync"]);
    wait_for("receive-time telemetry", || {
        handle.link_state().clock == glide_autopilot::ClockMode::ReceiveTime
            && handle.pose_at(monotonic_us().saturating_sub(300_000)).is_ok()
    })
    .await;
    let link = handle.link_state();
    assert!(link.samples_before_sync > 0 && link.clock_offset_us.is_none(), "{link:?}");
    assert_eq!(link.stamp_error_s, Some(AutopilotConfig::default().receive_time_error_s));
    // Stamped when received: behind the truth by the link's latency only (loopback).
    let t = monotonic_us() - 300_000;
    let pose = handle.pose_at(t).unwrap();
    let px4_s = (t as i64 + peer.offset_us) as f64 * 1e-6 - 10.0;
    let want = expected_position(px4_s);
    assert!((pose.position_enu_m - want).norm() < 0.5, "position {:?} vs {want:?}", pose.position_enu_m);
    actor.stop(None);
    drop(peer);
}

fn task(x: f64, y: f64) -> ScoutTask {
    ScoutTask {
        meta: Meta { source: VehicleId(1), boot_epoch: 1, seq: 0, stamp_us: 0 },
        scout: VehicleId(3),
        target: Point2::new(x, y),
        altitude_m: 15.0,
        lead_offset_m: 15.0,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scout_setpoints_stream_above_2_hz_toward_the_task() {
    let port = free_udp_port();
    let mut cfg = config(port);
    cfg.offboard = OffboardConfig { enabled: true, auto_arm: true, ..Default::default() };
    // The flight recorder's view of what the bridge sends.
    let observed = Arc::new(AtomicUsize::new(0));
    let count = observed.clone();
    let sent = SentObserver(Arc::new(move |m: &MavMessage| {
        if matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)) {
            count.fetch_add(1, Ordering::Relaxed);
        }
    }));
    let actor = start_observed(cfg, sent).await;
    let peer = spawn_peer(port, 7.0, None);
    let target = Point2::new(60.0, 40.0);
    // Keep the task fresh until the peer finishes.
    let tasker = {
        let actor = actor.clone();
        tokio::spawn(async move {
            loop {
                let _ = actor.cast(AutopilotMsg::Task(task(target.x, target.y)));
                tokio::time::sleep(Duration::from_millis(300)).await;
            }
        })
    };
    let s = tokio::task::spawn_blocking(move || summary(peer)).await.unwrap();
    tasker.abort();
    actor.stop(None);
    let sp = s["setpoints"].as_array().unwrap();
    assert!(sp.len() >= 10, "only {} setpoints", sp.len());
    let at = |i: usize, k: usize| sp[i][k].as_f64().unwrap();
    let (first, last) = (0, sp.len() - 1);
    let rate = (sp.len() - 1) as f64 / (at(last, 0) - at(first, 0));
    assert!(rate > 2.0, "setpoints at {rate:.1} Hz");
    let dist = |i: usize| ((at(i, 1) - target.x).powi(2) + (at(i, 2) - target.y).powi(2)).sqrt();
    assert!(dist(last) < dist(first) - 5.0, "setpoints do not approach the task: {} -> {}", dist(first), dist(last));
    assert!(s["offboard"].as_bool().unwrap() && s["armed"].as_bool().unwrap(), "{s}");
    let observed = observed.load(Ordering::Relaxed);
    assert!(observed >= sp.len(), "the observer saw {observed} of the {} setpoints the peer received", sp.len());
}

fn key_file(dir: &std::path::Path, key: &[u8; 32]) -> PathBuf {
    let p = dir.join("mavlink.key");
    std::fs::write(&p, key).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
    p
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn signing_required_rejects_unsigned_and_accepts_signed() {
    let dir = tempfile::tempdir().unwrap();
    let key = [0x5au8; 32];
    let hex: String = key.iter().map(|b| format!("{b:02x}")).collect();
    let signed = |port| AutopilotConfig {
        signing: SigningSection { key_path: Some(key_file(dir.path(), &key)), required: true, link_id: 1 },
        ..config(port)
    };

    let port = free_udp_port();
    let (actor, handle) = start(signed(port)).await;
    let peer = spawn_peer(port, 2.0, None);
    let _ = tokio::task::spawn_blocking(move || summary(peer)).await.unwrap();
    let link = handle.link_state();
    assert!(link.frames_dropped.unsigned > 50, "{link:?}");
    assert_eq!(link.frames_accepted, 0);
    assert!(!link.connected && link.signing_required);
    actor.stop(None);

    let port = free_udp_port();
    let (actor, handle) = start(signed(port)).await;
    let peer = spawn_peer(port, 4.0, Some(&hex));
    wait_for("signed telemetry", || {
        let l = handle.link_state();
        l.connected && l.frames_accepted > 50 && l.clock_offset_us.is_some()
    })
    .await;
    assert_eq!(handle.link_state().frames_dropped.unsigned, 0);
    actor.stop(None);
    drop(peer);

    // A peer signing with another key is dropped as badly signed.
    let port = free_udp_port();
    let (actor, handle) = start(signed(port)).await;
    let peer = spawn_peer(port, 2.0, Some(&"11".repeat(32)));
    let _ = tokio::task::spawn_blocking(move || summary(peer)).await.unwrap();
    let link = handle.link_state();
    assert!(link.frames_dropped.bad_signature > 50 && link.frames_accepted == 0, "{link:?}");
    actor.stop(None);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_survey_reaches_the_peer_item_by_item_in_order_and_is_started() {
    let port = free_udp_port();
    let mission_cfg = MissionConfig { enabled: true, auto_arm: true, ..Default::default() };
    let cfg = AutopilotConfig { mission: mission_cfg.clone(), ..config(port) };
    // A 60 × 40 m field at 15 m: 30 m footprint (90°), 24 m spacing, 2 m inside the edge.
    let field = Area::rectangle(Point2::new(0.0, 0.0), Point2::new(60.0, 40.0)).unwrap();
    let hfov = 90f64.to_radians();
    let mission = survey(&field, &mission_cfg, hfov, &FleetDatum::new(&Datum::default())).unwrap();
    let handle = AutopilotHandle::new(cfg.clone(), &Datum::default()).unwrap();
    handle.set_mission(mission.clone());
    let (actor, _handle, panels) = start_on(cfg, handle, None).await;
    let peer = spawn_peer(port, 6.0, None);
    let panel = || panels.snapshot().get(glide_autopilot::actor::PANEL).cloned().unwrap_or_default();
    wait_for("the peer flying the mission, its MISSION_CURRENT in the panel", || {
        let m = &panel()["mission"];
        m["state"] == "flying" && m["current"] == 0
    })
    .await;
    let s = tokio::task::spawn_blocking(move || summary(peer)).await.unwrap();
    actor.stop(None);
    assert_eq!((&s["mission_acked"], &s["mode"], &s["armed"]), (&true.into(), &"mission".into(), &true.into()), "{s}");
    // The waypoints the bridge was asked to fly: the survey's path, after a take-off at its start.
    let path = lawnmower(&field, footprint_m(15.0, hfov) * 0.8, 2.0).unwrap().path;
    let want: Vec<(MavCmd, Point2)> = std::iter::once((MavCmd::MAV_CMD_NAV_TAKEOFF, path[0]))
        .chain(path.iter().map(|&p| (MavCmd::MAV_CMD_NAV_WAYPOINT, p)))
        .collect();
    let got = s["mission"].as_array().unwrap();
    assert_eq!(got.len(), want.len(), "{s}");
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    for (k, (item, (command, at))) in got.iter().zip(&want).enumerate() {
        assert_eq!(item["seq"], k, "{item}");
        assert_eq!(item["command"], *command as u32, "{item}");
        assert_eq!(item["frame"], 3, "relative altitude: {item}");
        assert_eq!(f(&item["z"]), 15.0, "{item}");
        // 1e-7 degree is about 1 cm.
        let enu = Point2::new(f(&item["enu"][0]), f(&item["enu"][1]));
        assert!(enu.distance(*at) < 0.05, "item {k} at {enu:?}, not {at:?}");
    }
    assert_eq!(f(&got[1]["param2"]), mission_cfg.acceptance_radius_m, "the acceptance radius");
}
