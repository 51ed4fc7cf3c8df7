//! Georeferencing end to end in a live UAV against an independent flight controller: a real
//! `glide run` (uav-search: the MAVLink bridge, the detector in its own process, the
//! geolocation actor) talks MAVLink 2 to the pymavlink PX4 stand-in
//! (`actors/autopilot/tests/px4_peer.py`), whose boot clock runs seconds away from ours,
//! which answers TIMESYNC and whose telemetry reaches us 30 ms after the instant it
//! describes. This test is the camera: it renders each frame with the simulator's nadir
//! camera (`glide_sim::camera`, which shares no code with geolocation) from the peer's *true*
//! pose at the frame's capture instant, with a victim at a known ground point, and publishes
//! it into the vehicle's camera service. The victim the vehicle reports (its geolocation
//! panel in `glide status`) must lie within 0.5 m of the truth.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_autopilot::clock::monotonic_us;
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ShmConfig, ShmNode};
use glide_sim::camera::{box_targets, render_oriented, RenderCamera, TruePose};
use glide_sim::geometry::Aabb;
use glide_sim::World;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

mod support;
use support::{counter, root, run_live, until};

/// How far the reported victim may lie from the truth, metres.
const TOLERANCE_M: f64 = 0.5;
/// The peer's telemetry lag behind the frames, milliseconds.
const LAG_MS: u32 = 30;

/// Kills a child process when the test ends, however it ends.
struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The peer's trajectory (px4_peer.py) at PX4 seconds `t` since its start: fleet ENU
/// position, and the attitude as NED/FRD roll, pitch, yaw.
fn peer_state(t: f64) -> ([f64; 3], [f64; 3]) {
    ([10.0 + 2.0 * t, -5.0 + t, 15.0], [0.1, 0.05, 0.2 * t])
}

/// Body FLU → ENU from PX4's ZYX Euler angles (body FRD → NED), written out from the frames'
/// definitions: ENU = (y, x, −z) of NED, FLU = (x, −y, −z) of FRD.
fn flu_to_enu(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    let ned_from_frd = UnitQuaternion::from_euler_angles(roll, pitch, yaw).to_rotation_matrix().into_inner();
    let enu_from_ned = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let frd_from_flu = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1.0, -1.0));
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(enu_from_ned * ned_from_frd * frd_from_flu))
}

fn spawn_peer(port: u16) -> (Kill, i64) {
    let python = std::env::var_os("GLIDE_PYTHON").map_or_else(|| root().join(".venv/bin/python"), PathBuf::from);
    let mut child = Command::new(&python)
        .arg(root().join("actors/autopilot/tests/px4_peer.py"))
        .args(["--port", &port.to_string(), "--duration", "600", "--lag-ms", &LAG_MS.to_string()])
        .env("MAVLINK20", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {} ({e}): run scripts/setup", python.display()));
    let mut line = String::new();
    let stdout = child.stdout.as_mut().unwrap();
    let mut b = [0u8; 1];
    while stdout.read(&mut b).unwrap_or(0) == 1 && b[0] != b'\n' {
        line.push(b[0] as char);
    }
    let offset_us = line
        .strip_prefix("OFFSET_US ")
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("the peer did not start (pymavlink? run scripts/setup): {line:?}"));
    (Kill(child), offset_us)
}

/// A uav-search vehicle in `dir`: the bridge toward the peer on `port`, the detector on
/// model (a), the 640 x 480 camera with 90° across, geolocation's defaults.
fn config(dir: &Path, port: u16, prefix: &str) -> PathBuf {
    let path = dir.join("uav-search.toml");
    let lib = root().join(".tools/onnxruntime/libonnxruntime.so");
    let model = root().join("models/squares-640.onnx");
    assert!(lib.is_file() && model.is_file(), "run scripts/setup");
    std::fs::write(
        &path,
        format!(
            "[vehicle]\nname = \"uav-search\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n\
             [autopilot]\nconnection = \"udpin:127.0.0.1:{port}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n\
             [detection]\nenabled = true\nmodel = \"{}\"\nlibrary = \"{}\"\nwarmup_runs = 1\n\n\
             [camera]\nwidth = 640\nheight = 480\nfx = 320.0\nfy = 320.0\ncx = 319.5\ncy = 239.5\n",
            dir.display(),
            model.display(),
            lib.display()
        ),
    )
    .unwrap();
    path
}

fn last_victim(s: &serde_json::Value) -> Option<Point2> {
    let v = &s["panels"]["geolocation"]["last_victim"];
    Some(Point2::new(v["east_m"].as_f64()?, v["north_m"].as_f64()?))
}

/// The camera: renders the peer's true view at about 10 Hz into the camera service, with the
/// victim (once one is placed) on the ground.
fn camera(prefix: String, offset_us: i64, victim: Arc<Mutex<Option<Point2>>>, stop: Arc<AtomicBool>) {
    let cfg = ShmConfig { prefix, ..ShmConfig::default() };
    let node = ShmNode::open("glide-test-px4-camera", Duration::from_millis(500)).unwrap();
    let publisher = ImagePublisher::camera(&node, &cfg).unwrap();
    let cam = RenderCamera::with_hfov(640, 480, 90.0);
    let mut rgb = vec![0u8; cam.frame_len()];
    let mut id = 0;
    while !stop.load(Ordering::Relaxed) {
        let capture_us = monotonic_us();
        let t = (capture_us as i64 + offset_us) as f64 * 1e-6 - 10.0;
        let (position, [roll, pitch, yaw]) = peer_state(t);
        let pose =
            TruePose { position_enu_m: position, attitude_flu_to_enu: flu_to_enu(roll, pitch, yaw), ground_z_m: 0.0 };
        let victims: Vec<Point2> = victim.lock().unwrap().iter().copied().collect();
        let world = World {
            name: "px4-peer".into(),
            bounds_m: [400.0, 400.0],
            start: Pose2::new(0.0, 0.0, 0.0),
            victims,
            obstacles: Vec::new(),
            obstacle_boxes: Vec::<Aabb>::new(),
            area: glide_sim::world::bounds_area([400.0, 400.0]),
        };
        // The victim square's sides along the body's heading (ENU heading = 90° − NED yaw),
        // so model (a) sees an image-aligned rectangle; tilt skews it a little, and the
        // skewed square is filled out to its box as a trained detector would box it.
        render_oriented(&world, &cam, &pose, 1.0, std::f64::consts::FRAC_PI_2 - yaw, &mut rgb);
        box_targets(&mut rgb, cam.width, cam.height);
        id += 1;
        let header = ImageHeader {
            frame_id: id,
            capture_time_ns: capture_us * 1000,
            width: cam.width,
            height: cam.height,
            stride: cam.width * 3,
            pixel_format: PixelFormat::Rgb8 as u32,
        };
        publisher.publish_copy(header, &rgb).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_victim_rendered_from_the_peers_true_pose_is_reported_within_half_a_metre() {
    let dir = tempfile::tempdir().unwrap();
    let port = support::free_port();
    let prefix = format!("glide/px4peer-{}/uav-search", std::process::id());
    let cfg = config(dir.path(), port, &prefix);
    let _glide = run_live(&cfg, Some(&dir.path().join("glide.log")));
    let (_peer, offset_us) = spawn_peer(port);
    let (victim, stop) = (Arc::new(Mutex::new(None)), Arc::new(AtomicBool::new(false)));
    let cam = {
        let (prefix, victim, stop) = (prefix.clone(), victim.clone(), stop.clone());
        std::thread::spawn(move || camera(prefix, offset_us, victim, stop))
    };

    // The bridge synchronised and the detector warm: frames pass geolocation's gates.
    let ready = until(&cfg, "frames through geolocation", |s| counter(s, "uav-search/geolocation", "frames") >= 5);
    // Frames before the first telemetry have no pose.
    let no_pose = counter(&ready, "uav-search/geolocation", "no_pose");
    // The victim where the peer will be 3 s from now: it crosses the image's centre.
    let t_now = (monotonic_us() as i64 + offset_us) as f64 * 1e-6 - 10.0;
    let (at, _) = peer_state(t_now + 3.0);
    let truth = Point2::new(at[0], at[1]);
    *victim.lock().unwrap() = Some(truth);

    let s = until(&cfg, "a victim reported", |s| last_victim(s).is_some());
    stop.store(true, Ordering::Relaxed);
    cam.join().unwrap();
    let got = last_victim(&s).unwrap();
    let error = got.distance(truth);
    let panel = &s["panels"]["geolocation"];
    eprintln!("victim at {got:?}, truth {truth:?}: {error:.3} m; panel {panel}");
    assert!(error <= TOLERANCE_M, "the reported victim is {error:.3} m from the truth: {panel}");
    assert!(panel["last_victim"]["hits"].as_u64().unwrap() >= 3, "{panel}");
    assert_eq!(s["panels"]["autopilot"]["clock"], "synced", "{s}");
    // How many frames waited for their telemetry, or went without a pose, depends on how the
    // detector's latency compares with the 30 ms lag on this machine: reported, not asserted.
    let (waited, no_pose_now) =
        (counter(&s, "uav-search/geolocation", "waited"), counter(&s, "uav-search/geolocation", "no_pose"));
    eprintln!(
        "frames that waited for telemetry: {waited}; without a pose after start: {}",
        no_pose_now.saturating_sub(no_pose)
    );
}
