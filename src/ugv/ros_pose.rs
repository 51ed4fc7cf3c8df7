//! The `ros-odometry` pose source: `nav_msgs/msg/Odometry` from a ROS 2 localisation stack
//! (robot_localization's `odometry/filtered`) over rmw_zenoh, with no ROS installation.
//!
//! A Zenoh session of its own ([`glide_link::shell::RawSession`]: peer mode, no scouting,
//! `[pose_source] zenoh_connect`, by default rmw_zenohd's `tcp/127.0.0.1:7447`) subscribes
//! to rmw_zenoh's key for the topic ([`glide_pose::ros::odometry_key_expr`]); each sample's
//! payload goes to the source thread ([`glide_pose::shell::ros`]), which decodes it,
//! converts it to the fleet frame and hands the fix to the pose child like every other
//! source's, through the same gate. Undecodable payloads are counted by reason and logged
//! at most every 10 s.
//!
//! Why not the fleet link's session: that one reaches the other vehicles, with a short
//! lease and no discovery; a ROS graph is another Zenoh network on the host, and joining
//! them would route the fleet's keys to the ROS router and tie the link's lease to the
//! stack's.

use glide_link::shell::session::SessionSetup;
use glide_link::shell::{RawSession, ShellError};
use glide_pose::ros::{odometry_key_expr, KeyExprError};
use glide_pose::shell::ros::{payload_channel, spawn_ros_odometry};
use glide_pose::shell::{SourceError, SourceHandle};
use glide_pose::{PoseFix, PoseSourceConfig};

/// The session's lease, ms: Zenoh's default, as rmw_zenoh's nodes have. A stalled stack is
/// the gate's to notice (the pose goes stale), not the transport's.
const LEASE_MS: u64 = 10_000;

/// Why the source could not start.
#[derive(Debug, thiserror::Error)]
pub(crate) enum RosPoseError {
    /// The topic or type hash make no key expression.
    #[error("pose_source: {0}")]
    Key(#[from] KeyExprError),
    /// The session or its subscriber could not be opened.
    #[error("ros-odometry: {0}")]
    Zenoh(#[from] ShellError),
    /// The thread could not start.
    #[error(transparent)]
    Source(#[from] SourceError),
}

/// Open the session, subscribe to the topic and start the source thread; the thread owns
/// the session and the subscriber (both closed when it stops).
pub(crate) async fn spawn(
    cfg: &PoseSourceConfig,
    on_fix: impl Fn(PoseFix) + Send + 'static,
) -> Result<SourceHandle, RosPoseError> {
    let key = odometry_key_expr(cfg.domain_id, &cfg.topic, &cfg.type_hash)?;
    let setup = SessionSetup { listen: Vec::new(), connect: cfg.zenoh_connect.clone(), lease_ms: LEASE_MS };
    let session = RawSession::open(&setup).await?;
    let (tx, rx) = payload_channel();
    let subscriber = session.subscribe_raw(&key, move |s| tx.send(s.payload)).await?;
    tracing::info!(%key, connect = ?cfg.zenoh_connect, "pose: subscribed to ROS 2 odometry over Zenoh");
    Ok(spawn_ros_odometry(cfg, rx, (subscriber, session), on_fix)?)
}

#[cfg(test)]
mod tests {
    //! End to end with an independent peer: `scripts/examples/publish_odometry.py` (the
    //! `eclipse-zenoh` Python package) puts Odometry CDR on rmw_zenoh's key; the source
    //! receives it through its own session.

    use std::io::Write;
    use std::path::PathBuf;
    use std::process::{Child, Command, Stdio};
    use std::sync::mpsc;
    use std::time::Duration;

    use glide_pose::{FixQuality, FrameOffset, SourceKind};

    use super::*;

    /// Liveness bound (Python's start-up on a loaded 2-core machine), not a speed claim.
    const DEADLINE: Duration = Duration::from_secs(60);
    const COUNT: usize = 10;
    const BAD: u64 = 3;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    /// The project's Python: `GLIDE_PYTHON`, else `.venv/bin/python`, able to import zenoh.
    fn python() -> PathBuf {
        let python = std::env::var_os("GLIDE_PYTHON")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| root().join(".venv/bin/python"));
        match Command::new(&python).args(["-c", "import zenoh"]).output() {
            Ok(out) if out.status.success() => python,
            _ => panic!(
                "{} cannot import zenoh: run scripts/setup (or set GLIDE_PYTHON to a Python with eclipse-zenoh==1.10.2)",
                python.display()
            ),
        }
    }

    fn free_port() -> u16 {
        glide_runtime::ports::free_loopback_port().unwrap()
    }

    /// The publisher: 3 bad payloads then 10 messages at (3, 4) yaw 30° in the stack's
    /// frame, σ 0.05 m, 0.2 s old; it holds its session open until its stdin closes.
    fn publisher(endpoint: (&str, &str), big_endian: bool) -> Child {
        let mut cmd = Command::new(python());
        cmd.arg(root().join("scripts/examples/publish_odometry.py"))
            .args([endpoint.0, endpoint.1, "--domain-id", "3", "--topic", "/robot/odometry/filtered"])
            .args(["--x", "3", "--y", "4", "--z", "0.5", "--yaw-deg", "30", "--speed", "1.5", "--sigma", "0.05"])
            .args(["--age", "0.2", "--rate", "50", "--count", &COUNT.to_string(), "--bad", &BAD.to_string()])
            .arg("--hold")
            .stdin(Stdio::piped())
            .stdout(Stdio::null());
        if big_endian {
            cmd.arg("--big-endian");
        }
        cmd.spawn().expect("starting the example publisher")
    }

    fn config() -> PoseSourceConfig {
        PoseSourceConfig {
            kind: SourceKind::RosOdometry,
            topic: "robot/odometry/filtered".into(),
            domain_id: 3,
            frame_offset: FrameOffset { east_m: 100.0, north_m: -20.0, up_m: 1.0, yaw_deg: 90.0 },
            ..PoseSourceConfig::default()
        }
    }

    /// Wait for the fixes, let the publisher go, and check what arrived.
    fn check(mut child: Child, fixes: mpsc::Receiver<PoseFix>, source: SourceHandle) {
        let mut got = Vec::new();
        while got.len() < COUNT {
            match fixes.recv_timeout(DEADLINE) {
                Ok(f) => got.push(f),
                Err(_) => break,
            }
        }
        drop(child.stdin.take().map(|mut s| s.flush()));
        let status = child.wait().expect("the publisher's exit");
        assert!(status.success(), "the publisher failed ({status}); its stderr is above");
        assert_eq!(got.len(), COUNT, "{} of {COUNT} fixes arrived", got.len());
        let now = glide_runtime::clock::monotonic_us();
        for f in &got {
            // (3, 4) turned by 90° is (-4, 3), then moved by the offset.
            assert!((f.pose.x - 96.0).abs() < 1e-9 && (f.pose.y - -17.0).abs() < 1e-9, "{f:?}");
            assert!((f.z_m - 1.5).abs() < 1e-9);
            assert!((f.pose.heading_rad - 120f64.to_radians()).abs() < 1e-9);
            assert!((f.position_sigma_m.unwrap() - 0.05).abs() < 1e-12);
            assert_eq!((f.quality, f.speed_mps), (FixQuality::DeadReckoning, Some(1.5)));
            // Stamped 0.2 s before it was put: at least that old, and younger than the test.
            let age = now.saturating_sub(f.time_us);
            assert!(age >= 190_000 && age < DEADLINE.as_micros() as u64, "age {age} µs");
        }
        // The bad payloads went first: counted by the time the first fix arrived.
        let s = source.stats().snapshot();
        assert_eq!((s.ros.truncated, s.rejected_samples, s.nmea.fixes), (BAD, BAD, COUNT as u64));
        source.stop();
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_vehicles_source_connects_to_the_stack_and_decodes_big_endian_too() {
        let port = free_port();
        // The stack's side listens (as rmw_zenohd does); the source connects to it.
        let child = publisher(("--listen", &format!("tcp/127.0.0.1:{port}")), true);
        let cfg = PoseSourceConfig { zenoh_connect: vec![format!("tcp/127.0.0.1:{port}")], ..config() };
        let (fix_tx, fixes) = mpsc::channel();
        let source = spawn(&cfg, move |f| {
            let _ = fix_tx.send(f);
        })
        .await
        .expect("the source");
        tokio::task::spawn_blocking(move || check(child, fixes, source)).await.unwrap();
    }
}
