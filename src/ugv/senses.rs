//! The ground vehicle's own senses: the `pose` child (the configured pose source and the
//! pose-quality gate on motion) and the `lidar` child (the VLP-32C receiver), both feeding
//! the role's wiring like the simulated world's direct senses do.
//!
//! `pose` runs `[pose_source]` (`nmea-udp`, `nmea-serial`, `shm` or `ros-odometry`; under
//! `--simulate` with `[live] senses = "packets"`, the default, `simulated` means NMEA over UDP
//! from the simulated receiver, on an ephemeral loopback port as the LiDAR's packets are) and
//! hands every fix to the LiDAR's deskew. It steps `glide_pose::PoseGate` on every fix
//! and every [`GATE_PERIOD`]: while the gate holds, no pose reaches the wiring, so the
//! emergency brake — which brakes every command on a pose older than its
//! `max_evidence_age_s` — brakes and holds the cart, and the alarm [`POSE_ALARM`] (critical)
//! says why; it is cleared when the gate allows motion again. Its panel [`POSE_PANEL`] shows
//! the latest fix and the gate's verdict.
//!
//! `lidar` runs `glide_lidar::LidarReceiver` on `[lidar] bind` and emits, per revolution,
//! the window (to mapping and the brake's fallback) and the obstacle points (to the brake),
//! and publishes every return of the revolution as a point cloud on the iceoryx2 service
//! `<shm.prefix>/<shm.cloud.name>` (`lidar/points`: a `CloudHeader` and 16-byte
//! `CloudPoint`s, fleet ENU, stamped on CLOCK_MONOTONIC) for any other consumer on the host;
//! without that service it runs on and raises the warning alarm [`CLOUD_ALARM`]. A receiver
//! thread that dies (its socket failed, or it panicked) fails the child with the cause, and
//! the supervisor restarts it.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_lidar::{LidarConfig, LidarFrame, LidarReceiver, PoseSink};
use glide_messages::shm::{CloudHeader, CloudPoint};
use glide_params::Datum;
use glide_pose::shell::{SourceHandle, StatsSnapshot};
use glide_pose::{Motion, PoseFix, PoseGate, PoseSourceConfig, SourceKind};
use glide_roles::ugv::UgvOutput;
use glide_runtime::clock::monotonic_us;
use glide_runtime::shm::{CloudPublisher, ShmConfig, ShmNode};
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, Hardware, PanelBoard, RestartType, Severity};
use glide_sim_live::world::PacketSenses;
use glide_sim_live::{SenseTargets, Senses};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

use crate::config::VehicleConfig;

#[path = "ros_pose.rs"]
mod ros_pose;

/// The pose child's name (`ugv/pose`).
pub(crate) const POSE_CHILD: &str = "pose";
/// The LiDAR child's name (`ugv/lidar`).
pub(crate) const LIDAR_CHILD: &str = "lidar";
/// The alarm raised while the pose gate holds the vehicle.
pub(crate) const POSE_ALARM: &str = "pose/quality";
/// The alarm raised while the LiDAR's point cloud has no iceoryx2 service (a warning).
pub(crate) const CLOUD_ALARM: &str = "lidar/cloud";
/// The pose child's panel in `glide status`.
pub(crate) const POSE_PANEL: &str = "pose";
/// How often the gate is stepped without a fix (a silent source goes stale).
const GATE_PERIOD: Duration = Duration::from_millis(50);
/// Where the vehicle's sockets for the simulated senses bind: loopback, a port of the
/// kernel's choosing (the simulated world learns it).
const SIMULATED_BIND: &str = "127.0.0.1:0";
/// How often the LiDAR's counters are copied into the ones `glide status` shows.
const COUNTER_PERIOD: Duration = Duration::from_millis(200);

/// The vehicle's own senses to run, and where the simulated world sends its packets.
pub(crate) struct OwnSenses {
    pose: PoseChildSetup,
    lidar: LidarChildSetup,
    /// `--simulate` with `[live] senses = "packets"`: the world's side.
    pub(crate) packets: Option<PacketSenses>,
}

impl OwnSenses {
    /// The `pose` and `lidar` children, emitting into `sink`.
    pub(crate) fn children(self, sink: SenseSink) -> Vec<ChildSpec> {
        let slot = PoseSinkSlot::default();
        vec![pose_child(self.pose, sink.clone(), slot.clone()), lidar_child(self.lidar, sink, slot)]
    }
}

/// Which senses the vehicle runs itself: on real hardware always; under `--simulate` only
/// with the live world and `[live] senses = "packets"` (then `[pose_source] kind =
/// "simulated"` is NMEA over UDP from the simulated receiver), never when a test drives the
/// senses itself (`world` false).
pub(crate) fn plan(cfg: &VehicleConfig, hardware: Hardware, world: bool) -> Option<OwnSenses> {
    let packets = match hardware {
        Hardware::Real => false,
        Hardware::Simulated if world && cfg.live.senses == Senses::Packets => true,
        Hardware::Simulated => return None,
    };
    // The simulated receiver and LiDAR send over loopback to whatever port the vehicle's
    // sockets bind, so several simulated vehicles (and tests) share a host: an ephemeral
    // one. The configured LiDAR `bind` is the cart's sensor network.
    let mut pose = cfg.pose_source.clone();
    let mut lidar = cfg.lidar.clone();
    if packets {
        if pose.kind == SourceKind::Simulated {
            pose.kind = SourceKind::NmeaUdp;
            pose.bind = SIMULATED_BIND.into();
        }
        lidar.bind = SIMULATED_BIND.into();
    }
    let targets = SenseTargets::default();
    let world_side = packets.then(|| PacketSenses {
        targets: targets.clone(),
        datum: cfg.fleet.datum,
        antenna: cfg.pose_source.antenna,
        mount: cfg.lidar.settings(cfg.mapping.resolution_m).mount,
    });
    Some(OwnSenses {
        pose: PoseChildSetup {
            cfg: pose,
            datum: cfg.fleet.datum,
            shm: cfg.shm.clone(),
            vehicle: cfg.vehicle.name.clone(),
            bound: packets.then(|| targets.nmea.clone()),
        },
        lidar: LidarChildSetup {
            cfg: lidar,
            resolution_m: cfg.mapping.resolution_m,
            shm: cfg.shm.clone(),
            vehicle: cfg.vehicle.name.clone(),
            bound: packets.then(|| targets.lidar.clone()),
        },
        packets: world_side,
    })
}

/// Where the senses go: the wiring, and the LiDAR's pose input once it runs.
pub(crate) type SenseSink = Arc<dyn Fn(UgvOutput) + Send + Sync>;

/// The running LiDAR's pose input, shared with the pose child across both's restarts.
pub(crate) type PoseSinkSlot = Arc<Mutex<Option<PoseSink>>>;

/// What the pose child reads from the vehicle's config.
#[derive(Clone)]
pub(crate) struct PoseChildSetup {
    /// `[pose_source]`, its `kind` already the one to run.
    pub(crate) cfg: PoseSourceConfig,
    /// The fleet datum.
    pub(crate) datum: Datum,
    /// `[shm]` (for `kind = "shm"`).
    pub(crate) shm: ShmConfig,
    /// The vehicle's name (the iceoryx2 node's).
    pub(crate) vehicle: String,
    /// Where the NMEA socket's address is published (for the simulated receiver).
    pub(crate) bound: Option<Arc<Mutex<Option<SocketAddr>>>>,
}

/// Counters of the pose child, kept across its restarts.
#[derive(Clone, Default)]
struct PoseCounters {
    fixes: Arc<AtomicU64>,
    sentences: Arc<AtomicU64>,
    rejected: Arc<AtomicU64>,
    held: Arc<AtomicU64>,
}

/// The pose child.
pub(crate) fn pose_child(setup: PoseChildSetup, sink: SenseSink, lidar: PoseSinkSlot) -> ChildSpec {
    let counters = PoseCounters::default();
    let c = counters.clone();
    ChildSpec::new(POSE_CHILD, RestartType::Permanent, move |ctx| {
        Ok((
            PoseActor,
            PoseArgs {
                setup: setup.clone(),
                sink: sink.clone(),
                lidar: lidar.clone(),
                alarms: ctx.alarms().clone(),
                panels: ctx.panels().clone(),
                counters: counters.clone(),
            },
        ))
    })
    .with_counter("fixes", c.fixes)
    .with_counter("sentences", c.sentences)
    .with_counter("rejected", c.rejected)
    .with_counter("held", c.held)
}

struct PoseActor;

struct PoseArgs {
    setup: PoseChildSetup,
    sink: SenseSink,
    lidar: PoseSinkSlot,
    alarms: AlarmBoard,
    panels: PanelBoard,
    counters: PoseCounters,
}

#[derive(Debug)]
enum PoseMsg {
    Fix(PoseFix),
    Tick,
}

struct PoseState {
    args: PoseArgs,
    gate: PoseGate,
    /// Kept open while the source runs (`kind = "shm"`).
    _node: Option<ShmNode>,
    source: Option<SourceHandle>,
    /// Why there is no source (real hardware with `kind = "simulated"`).
    no_source: Option<String>,
    timer: JoinHandle<()>,
    /// The last fix emitted (for the sign of the speed).
    last: Option<PoseFix>,
    /// The last verdict, for the alarm's transitions.
    motion: Option<Motion>,
    counted: StatsSnapshot,
}

/// The panel [`POSE_PANEL`].
#[derive(serde::Serialize)]
struct PosePanel {
    source: SourceKind,
    motion: &'static str,
    reason: Option<String>,
    x: Option<f64>,
    y: Option<f64>,
    heading_rad: Option<f64>,
    quality: Option<String>,
    position_sigma_m: Option<f64>,
    age_s: Option<f64>,
}

impl Actor for PoseActor {
    type Msg = PoseMsg;
    type State = PoseState;
    type Arguments = PoseArgs;

    async fn pre_start(&self, myself: ActorRef<PoseMsg>, args: PoseArgs) -> Result<PoseState, ActorProcessingErr> {
        let cfg = &args.setup.cfg;
        let me = myself.clone();
        let on_fix = move |f: PoseFix| {
            let _ = me.cast(PoseMsg::Fix(f));
        };
        let (mut node, mut no_source) = (None, None);
        let source = match cfg.kind {
            SourceKind::NmeaUdp => Some(glide_pose::shell::udp::spawn_nmea_udp(cfg, &args.setup.datum, on_fix)?),
            SourceKind::NmeaSerial => {
                Some(glide_pose::shell::serial::spawn_nmea_serial(cfg, &args.setup.datum, on_fix)?)
            }
            SourceKind::Shm => {
                let cleanup = Duration::from_millis(args.setup.shm.cleanup_timeout_ms);
                let n = ShmNode::open(&format!("{}-pose", args.setup.vehicle), cleanup)?;
                let service = format!("{}/{}", args.setup.shm.prefix, cfg.service);
                let s = glide_pose::shell::shm::spawn_shm_pose(&n, &service, on_fix)?;
                tracing::info!(%service, "pose: subscribed to the pose service");
                node = Some(n);
                Some(s)
            }
            SourceKind::RosOdometry => Some(ros_pose::spawn(cfg, on_fix).await?),
            SourceKind::Simulated => {
                no_source = Some("no pose source: [pose_source] kind = \"simulated\" on real hardware".to_owned());
                None
            }
        };
        if let (Some(s), Some(slot)) = (&source, &args.setup.bound) {
            *slot.lock().unwrap_or_else(|p| p.into_inner()) = s.local_addr();
        }
        if let Some(a) = source.as_ref().and_then(SourceHandle::local_addr) {
            tracing::info!(addr = %a, "pose: NMEA over UDP");
        }
        let timer = tokio::spawn(async move {
            let mut every = tokio::time::interval(GATE_PERIOD);
            every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            loop {
                every.tick().await;
                if myself.cast(PoseMsg::Tick).is_err() {
                    return;
                }
            }
        });
        let gate = PoseGate::new(args.setup.cfg.gate.clone());
        Ok(PoseState {
            args,
            gate,
            _node: node,
            source,
            no_source,
            timer,
            last: None,
            motion: None,
            counted: StatsSnapshot::default(),
        })
    }

    async fn post_stop(&self, _: ActorRef<PoseMsg>, st: &mut PoseState) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        if let Some(s) = st.source.take() {
            // Joining the source's thread waits at most one read timeout (100 ms).
            let _ = tokio::task::spawn_blocking(move || s.stop()).await;
        }
        Ok(())
    }

    async fn handle(&self, _: ActorRef<PoseMsg>, msg: PoseMsg, st: &mut PoseState) -> Result<(), ActorProcessingErr> {
        let now = monotonic_us();
        match msg {
            PoseMsg::Fix(f) => {
                if let Some(sink) = &*st.args.lidar.lock().unwrap_or_else(|p| p.into_inner()) {
                    sink.push(f.time_us, f.pose);
                }
                let motion = st.gate.step(Some(&f), now);
                if motion.is_allowed() {
                    let speed_mps = signed_speed(st.last.as_ref(), &f);
                    (st.args.sink)(UgvOutput::Pose { pose: f.pose, speed_mps });
                }
                st.last = Some(f);
                verdict(st, motion, now);
            }
            PoseMsg::Tick => {
                if st.source.as_ref().is_some_and(SourceHandle::is_finished) {
                    return Err("the pose source's thread ended".into());
                }
                let motion = st.gate.step(None, now);
                verdict(st, motion, now);
                count(st);
            }
        }
        Ok(())
    }
}

/// The fix's speed, signed by the motion since the last fix (RMC's speed has no sign; a
/// source without a speed gets the one of the displacement).
fn signed_speed(last: Option<&PoseFix>, f: &PoseFix) -> f64 {
    let along = last.and_then(|l| {
        let dt = f.time_us.checked_sub(l.time_us)? as f64 * 1e-6;
        (dt > 1e-3).then(|| {
            let (s, c) = f.pose.heading_rad.sin_cos();
            ((f.pose.x - l.pose.x) * c + (f.pose.y - l.pose.y) * s) / dt
        })
    });
    match (f.speed_mps.filter(|v| v.is_finite()), along) {
        (Some(v), Some(a)) if a < -0.05 => -v.abs(),
        (Some(v), _) => v.abs(),
        (None, Some(a)) => a,
        (None, None) => 0.0,
    }
}

/// Raise, update or clear the alarm for `motion`, and refresh the panel.
fn verdict(st: &mut PoseState, motion: Motion, now: u64) {
    let was_allowed = st.motion.is_some_and(|m| m.is_allowed());
    match (&motion, &st.no_source) {
        (_, Some(why)) => st.args.alarms.raise(POSE_ALARM, Severity::Critical, format!("{why}: braking and holding")),
        (Motion::Hold(reason), None) => {
            if st.motion != Some(motion) {
                st.args.alarms.raise(
                    POSE_ALARM,
                    Severity::Critical,
                    format!("{reason}: braking and holding (no pose reaches the wiring)"),
                );
            }
            if was_allowed {
                st.args.counters.held.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(%reason, "pose gate: holding the vehicle");
            }
        }
        (Motion::Allowed, None) => {
            if !was_allowed && st.args.alarms.clear(POSE_ALARM) {
                tracing::info!("pose gate: motion allowed");
            }
        }
    }
    // The panel at most every gate period's worth of fixes (ticks refresh it).
    st.motion = Some(motion);
    let latest = st.gate.latest().copied();
    let panel = PosePanel {
        source: st.args.setup.cfg.kind,
        motion: if motion.is_allowed() { "allowed" } else { "hold" },
        reason: match motion {
            Motion::Hold(r) => Some(r.to_string()),
            Motion::Allowed => None,
        },
        x: latest.map(|f| f.pose.x),
        y: latest.map(|f| f.pose.y),
        heading_rad: latest.map(|f| f.pose.heading_rad),
        quality: latest.map(|f| f.quality.to_string()),
        position_sigma_m: latest.and_then(|f| f.position_sigma_m),
        age_s: latest.map(|f| now.abs_diff(f.time_us) as f64 * 1e-6),
    };
    st.args.panels.publish(POSE_PANEL, &panel);
}

/// Add what the source counted since the last look to the status counters.
fn count(st: &mut PoseState) {
    let Some(s) = &st.source else { return };
    let now = s.stats().snapshot();
    let c = &st.args.counters;
    let was = st.counted;
    let bad = |s: &StatsSnapshot| s.nmea.bad.total() + s.rejected_samples;
    c.fixes.fetch_add(now.nmea.fixes.saturating_sub(was.nmea.fixes), Ordering::Relaxed);
    c.sentences.fetch_add(now.nmea.sentences.saturating_sub(was.nmea.sentences), Ordering::Relaxed);
    c.rejected.fetch_add(bad(&now).saturating_sub(bad(&was)), Ordering::Relaxed);
    st.counted = now;
}

/// What the LiDAR child reads from the vehicle's config.
#[derive(Clone)]
pub(crate) struct LidarChildSetup {
    /// `[lidar]`.
    pub(crate) cfg: LidarConfig,
    /// The map's cell size, metres (the window's).
    pub(crate) resolution_m: f64,
    /// `[shm]` (the point-cloud service).
    pub(crate) shm: ShmConfig,
    /// The vehicle's name (the iceoryx2 node's).
    pub(crate) vehicle: String,
    /// Where the packet socket's address is published (for the simulated LiDAR).
    pub(crate) bound: Option<Arc<Mutex<Option<SocketAddr>>>>,
}

/// Counters of the LiDAR child, kept across its restarts.
#[derive(Clone, Default)]
struct LidarShellCounters {
    packets: Arc<AtomicU64>,
    bad: Arc<AtomicU64>,
    revolutions: Arc<AtomicU64>,
    without_pose: Arc<AtomicU64>,
    clouds: Arc<AtomicU64>,
    clouds_failed: Arc<AtomicU64>,
}

/// The LiDAR child.
pub(crate) fn lidar_child(setup: LidarChildSetup, sink: SenseSink, poses: PoseSinkSlot) -> ChildSpec {
    let counters = LidarShellCounters::default();
    let c = counters.clone();
    ChildSpec::new(LIDAR_CHILD, RestartType::Permanent, move |ctx| {
        Ok((
            LidarActor,
            LidarArgs {
                setup: setup.clone(),
                sink: sink.clone(),
                poses: poses.clone(),
                counters: counters.clone(),
                alarms: ctx.alarms().clone(),
            },
        ))
    })
    .with_counter("packets", c.packets)
    .with_counter("bad", c.bad)
    .with_counter("revolutions", c.revolutions)
    .with_counter("revolutions_without_pose", c.without_pose)
    .with_counter("clouds", c.clouds)
    .with_counter("clouds_failed", c.clouds_failed)
}

struct LidarActor;

struct LidarArgs {
    setup: LidarChildSetup,
    sink: SenseSink,
    poses: PoseSinkSlot,
    counters: LidarShellCounters,
    alarms: AlarmBoard,
}

struct LidarState {
    args: LidarArgs,
    receiver: Option<LidarReceiver>,
    timer: JoinHandle<()>,
    /// What the receiver had counted at the last look: packets, bad, revolutions, without pose.
    counted: [u64; 4],
    /// The point-cloud publisher's node, while there is one.
    _node: Option<ShmNode>,
}

impl Actor for LidarActor {
    type Msg = ();
    type State = LidarState;
    type Arguments = LidarArgs;

    async fn pre_start(&self, myself: ActorRef<()>, args: LidarArgs) -> Result<LidarState, ActorProcessingErr> {
        let cfg = &args.setup.cfg;
        let bind: SocketAddr = cfg.bind.parse()?;
        let calibration = cfg.load_calibration()?;
        let sink = args.sink.clone();
        let shm = &args.setup.shm;
        // The cloud is for other consumers: without it the vehicle drives on the window and
        // points, with a warning.
        let opened =
            ShmNode::open(&format!("{}-lidar", args.setup.vehicle), Duration::from_millis(shm.cleanup_timeout_ms))
                .map_err(|e| e.to_string())
                .and_then(|node| CloudPublisher::cloud(&node, shm).map(|p| (node, p)).map_err(|e| e.to_string()));
        let (node, mut cloud, service) = match opened {
            Ok((node, publisher)) => {
                args.alarms.clear(CLOUD_ALARM);
                let service = publisher.service().to_owned();
                let out = CloudOut {
                    publisher,
                    seq: 0,
                    published: args.counters.clouds.clone(),
                    failed: args.counters.clouds_failed.clone(),
                };
                (Some(node), Some(out), service)
            }
            Err(e) => {
                tracing::warn!(error = %e, "lidar: no point-cloud service; the window and points still reach the vehicle");
                args.alarms.raise(CLOUD_ALARM, Severity::Warning, format!("the point cloud is not published: {e}"));
                (None, None, "none".to_owned())
            }
        };
        let receiver = LidarReceiver::spawn(
            bind,
            calibration,
            cfg.settings(args.setup.resolution_m),
            monotonic_us,
            move |frame: LidarFrame| {
                if let Some(c) = &mut cloud {
                    c.publish(&frame);
                }
                // The window first: the wiring derives coarse points from its cells for the
                // brake; the revolution's own points then replace them.
                sink(UgvOutput::Lidar(frame.window));
                sink(UgvOutput::LidarPoints(frame.obstacles));
            },
        )
        .map_err(|e| format!("binding the LiDAR socket {bind}: {e}"))?;
        tracing::info!(addr = %receiver.local_addr(), cloud = %service, "lidar: VLP-32C packets");
        *args.poses.lock().unwrap_or_else(|p| p.into_inner()) = Some(receiver.pose_sink());
        if let Some(slot) = &args.setup.bound {
            *slot.lock().unwrap_or_else(|p| p.into_inner()) = Some(receiver.local_addr());
        }
        let timer = tokio::spawn(async move {
            let mut every = tokio::time::interval(COUNTER_PERIOD);
            loop {
                every.tick().await;
                if myself.cast(()).is_err() {
                    return;
                }
            }
        });
        Ok(LidarState { args, receiver: Some(receiver), timer, counted: [0; 4], _node: node })
    }

    async fn post_stop(&self, _: ActorRef<()>, st: &mut LidarState) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        *st.args.poses.lock().unwrap_or_else(|p| p.into_inner()) = None;
        if let Some(r) = st.receiver.take() {
            let _ = tokio::task::spawn_blocking(move || r.stop()).await;
        }
        Ok(())
    }

    async fn handle(&self, _: ActorRef<()>, _: (), st: &mut LidarState) -> Result<(), ActorProcessingErr> {
        let Some(r) = &mut st.receiver else { return Ok(()) };
        if let Some(failure) = r.failure() {
            st.receiver = None;
            return Err(failure.into());
        }
        let c = r.counters();
        let bad: u64 = c.bad_packets.iter().map(|b| b.load(Ordering::Relaxed)).sum();
        let now = [
            c.packets.load(Ordering::Relaxed),
            bad,
            c.revolutions.load(Ordering::Relaxed),
            c.revolutions_without_pose.load(Ordering::Relaxed),
        ];
        let out = &st.args.counters;
        for (i, target) in [&out.packets, &out.bad, &out.revolutions, &out.without_pose].into_iter().enumerate() {
            target.fetch_add(now[i].saturating_sub(st.counted[i]), Ordering::Relaxed);
        }
        st.counted = now;
        Ok(())
    }
}

/// The point-cloud side of the LiDAR child, on the receiver's thread.
struct CloudOut {
    publisher: CloudPublisher,
    seq: u64,
    published: Arc<AtomicU64>,
    failed: Arc<AtomicU64>,
}

impl CloudOut {
    /// Publish every return of `frame`; a failure is counted and logged, never fatal (the
    /// cloud is for other consumers, the vehicle drives on the window and points).
    fn publish(&mut self, frame: &LidarFrame) {
        let header = |points: usize| CloudHeader {
            seq: self.seq + 1,
            start_time_ns: vehicle_us_to_monotonic_ns(frame.start_us),
            end_time_ns: vehicle_us_to_monotonic_ns(frame.end_us),
            points: u32::try_from(points).unwrap_or(u32::MAX),
            point_stride: std::mem::size_of::<CloudPoint>() as u32,
        };
        let n = frame.points.len();
        let sent = self.publisher.loan(header(n), n * std::mem::size_of::<CloudPoint>()).and_then(|mut loan| {
            for (bytes, p) in loan.payload_mut().chunks_exact_mut(16).zip(&frame.points) {
                let point = CloudPoint {
                    x_m: p.x as f32,
                    y_m: p.y as f32,
                    z_m: p.z as f32,
                    dt_us: (p.time_us - frame.start_us) as f32,
                };
                for (dst, src) in bytes.iter_mut().zip(point.to_bytes()) {
                    dst.write(src);
                }
            }
            // SAFETY: the loop wrote all `n` points of 16 bytes: the whole loan.
            unsafe { loan.assume_written() }.send()
        });
        match sent {
            Ok(_) => {
                self.seq += 1;
                self.published.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) => {
                // One line for the first failure and then one in a hundred.
                if self.failed.fetch_add(1, Ordering::Relaxed).is_multiple_of(100) {
                    tracing::warn!(error = %e, points = n, "lidar: the point cloud was not published");
                }
            }
        }
    }
}

/// `t_us` of the vehicle clock ([`monotonic_us`]) as nanoseconds of CLOCK_MONOTONIC, the
/// host-wide clock other processes share.
fn vehicle_us_to_monotonic_ns(t_us: f64) -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    let now_ns = ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64;
    let ago_ns = (monotonic_us() as f64 - t_us) * 1e3;
    (now_ns - ago_ns).max(0.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::Pose2;
    use glide_pose::{FixQuality, HeadingOrigin};

    fn fix(x: f64, t_us: u64, speed: Option<f64>) -> PoseFix {
        PoseFix {
            pose: Pose2::new(x, 0.0, 0.0),
            z_m: 0.0,
            speed_mps: speed,
            quality: FixQuality::RtkFixed,
            position_sigma_m: None,
            time_us: t_us,
            heading_time_us: Some(t_us),
            heading_origin: HeadingOrigin::TrueHeading,
        }
    }

    #[test]
    fn the_speed_takes_the_sign_of_the_motion() {
        let a = fix(0.0, 1_000_000, Some(1.0));
        assert_eq!(signed_speed(None, &a), 1.0);
        assert_eq!(signed_speed(Some(&a), &fix(0.1, 1_100_000, Some(1.0))), 1.0);
        assert_eq!(signed_speed(Some(&a), &fix(-0.1, 1_100_000, Some(1.0))), -1.0);
        let v = signed_speed(Some(&a), &fix(-0.1, 1_100_000, None));
        assert!((v + 1.0).abs() < 1e-9, "{v}");
    }
}
