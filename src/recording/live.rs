//! A live vehicle's flight recorder (`[recorder]` of the vehicle file, on by default).
//!
//! [`LiveRecording::open`] starts a rotating [`Recorder`] behind its bounded queue and
//! writer thread, before the tree starts. On the UGV every actor shell shows it each step of
//! its core ([`LiveRecording::tap`]: the time the shell read, the input, the outputs), the
//! wiring shows it what reaches the sinks and what the sources inject, and each shell says
//! when its core starts afresh — the channels `glide sim --mcap` writes, so `glide replay`
//! replays a live vehicle's files through the cores too. Each shell also shows it its
//! node's state every `[recorder] keyframe_every_s` (a node keyframe), and the flow's setup
//! starts every file, so a rotated file replays on its own from each node's first keyframe
//! in it (an isolated planner's state is in its child process: its steps replay from its
//! next start). The UGV's PACMOD frames are a view ([`LiveRecording::pacmod_frames`]).
//! Every role records its pose, transform and GNSS fix, and the supervisor's events as log
//! lines ([`child`]); a UAV also its camera,
//! downsampled, with its detections drawn over it ([`super::camera`],
//! [`LiveRecording::detections`]), what it sends PX4 ([`LiveRecording::px4_commands`]) and
//! the messages it receives from the fleet ([`child`]), and its geolocation core's setup at
//! each start, every step and its keyframes ([`LiveRecording::geolocation_tap`]), which
//! `glide replay` replays too.
//! Log times are UTC: the vehicle's monotonic clock placed on its system clock at the start.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use glide_autopilot::actor::SentObserver;
use glide_autopilot::mavlink_common::MavMessage;
use glide_detection::{FrameDetections, Label};
use glide_drive_by_wire::bus::FrameObserver;
use glide_drive_by_wire::codec::PacmodFrame;
use glide_geolocation::record::{FrameInput, GeoSetup, GeoState};
use glide_geolocation::GeoReport;
use glide_heartbeat::StateBoard;
use glide_messages::shm::ImageHeader;
use glide_messages::Pose2;
use glide_recorder::camera::{annotations, camera_view, ViewBox};
use glide_recorder::foxglove as fg;
use glide_recorder::foxglove::WellKnown;
use glide_recorder::metadata::CLOCK;
use glide_recorder::{Alarm, ChannelId, FileMetadata, RecordError, Recorder, RecorderQueue, RecorderThread};
use glide_roles::ugv::{Delivery, NodeState, UgvNode, UgvOutput};
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::Role;
use glide_runtime::link::SharedLink;
use glide_runtime::shm::ShmConfig;
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, PanelBoard, RestartType, Severity, TreeEvent};
use glide_runtime::tap::{CoreTap, StepTap};
use glide_sim::record::FlowSetup;
use ractor::{Actor, ActorProcessingErr, ActorRef};

use super::camera::CameraView;
use super::geolocation::GeoChannels;
use super::link::keepalive;
use super::ugv::{self, wire_kind, UgvRecording};
use super::views::VehicleViews;
use super::writer::{LogClock, Writer};
use crate::config::VehicleConfig;

/// The recorder's name in its vehicle's tree.
pub(crate) const CHILD_NAME: &str = "recorder";

/// What a role records onto.
enum Kind {
    /// The UGV: its core inputs and views.
    Ugv(Box<Mutex<UgvRecording<RecorderQueue>>>),
    /// A UAV: the common views, the camera and its detections.
    Uav(Box<Mutex<UavRecording>>),
}

/// The channels a role's recording registered.
enum Registered {
    /// The UGV's, and its PACMOD frames' view.
    Ugv((ugv::UgvChannels, VehicleViews), ChannelId),
    /// A UAV's: the common views, the camera, the detections, and with a detector the
    /// geolocation core's.
    Uav(VehicleViews, ChannelId, ChannelId, Option<GeoChannels>),
}

/// A UAV's recording.
struct UavRecording {
    w: Writer<RecorderQueue>,
    views: VehicleViews,
    /// `/<role>/camera`: the camera view.
    camera: ChannelId,
    /// `/<role>/detections`: the detections over it.
    detections: ChannelId,
    /// The geolocation core's inputs, when the UAV detects.
    geolocation: Option<GeoChannels>,
}

/// Where a UAV's camera view comes from: the camera service, at this rate.
#[derive(Clone)]
struct CameraSource {
    shm: ShmConfig,
    node_name: String,
    hz: f64,
}

/// A live vehicle's recording (see the module docs); shared by the taps and the child.
pub(crate) struct LiveRecording {
    kind: Kind,
    queue: RecorderQueue,
    thread: Mutex<Option<RecorderThread>>,
    dir: PathBuf,
    clock: LogClock,
    /// The camera view's width at most, pixels.
    camera_width_px: u32,
    camera: Option<CameraSource>,
    /// `[recorder] keyframe_every_s`.
    keyframe_every_s: f64,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl LiveRecording {
    /// Start recording `cfg`'s vehicle into `cfg.recorder.dir`; the UGV's recording starts
    /// with its flow's `setup`. `None` when the vehicle does not record.
    pub(crate) fn open(cfg: &VehicleConfig, setup: Option<&FlowSetup>) -> Result<Option<Arc<Self>>, RecordError> {
        if !cfg.recorder.enabled {
            return Ok(None);
        }
        let role = cfg.role();
        let clock = LogClock::vehicle();
        let (zero_utc_ns, zero_us) = clock.epoch();
        let mut config_text = cfg.source.as_ref().and_then(|p| std::fs::read_to_string(p).ok()).unwrap_or_default();
        for setting in &cfg.overrides {
            config_text.push_str(&format!("\n# --set {setting}"));
        }
        let d = &cfg.fleet.datum;
        let datum = (d.latitude_deg, d.longitude_deg, d.altitude_m);
        let metadata = FileMetadata::new()
            .vehicle(&cfg.vehicle.name, role.as_str(), &config_text)
            .datum(datum.0, datum.1, datum.2);
        let metadata = metadata.record(
            CLOCK,
            [
                ("clock", "utc".to_owned()),
                ("epoch_utc_ns", zero_utc_ns.to_string()),
                ("epoch_monotonic_us", zero_us.to_string()),
            ],
        );
        let mut rec = Recorder::rotating(cfg.recorder.clone(), &cfg.vehicle.name, metadata)?;
        let registered = if role == Role::Ugv {
            let channels = ugv::register(&mut rec, datum);
            Registered::Ugv(channels, ugv::register_pacmod(&mut rec))
        } else {
            let views = VehicleViews::register(&mut rec, role.as_str(), datum);
            let camera = rec.channel(WellKnown::CompressedImage.channel(&format!("/{}/camera", role.as_str())));
            let detections =
                rec.channel(WellKnown::ImageAnnotations.channel(&format!("/{}/detections", role.as_str())));
            let geolocation = cfg.detection.enabled.then(|| GeoChannels::register(&mut rec, role.as_str()));
            Registered::Uav(views, camera, detections, geolocation)
        };
        let (queue, thread) = RecorderQueue::spawn(rec, move || clock.ns(monotonic_us()))?;
        let w = Writer::new(queue.clone(), clock);
        let kind = match registered {
            Registered::Ugv(channels, pacmod) => {
                let mut r = UgvRecording::new(w, channels).with_pacmod(pacmod);
                if let Some(setup) = setup {
                    r.setup(monotonic_us(), setup);
                }
                Kind::Ugv(Box::new(Mutex::new(r)))
            }
            Registered::Uav(views, camera, detections, geolocation) => {
                Kind::Uav(Box::new(Mutex::new(UavRecording { w, views, camera, detections, geolocation })))
            }
        };
        let dir = cfg.recorder.dir.clone();
        tracing::info!(dir = %dir.display(), "recording the mission");
        // A UAV with a camera service (a detector reads it, or a source writes it).
        let has_camera = cfg.detection.enabled || cfg.camera_source.runs_a_source() || cfg.live.camera;
        let camera = (role != Role::Ugv && has_camera).then(|| CameraSource {
            shm: cfg.shm.clone(),
            node_name: format!("glide-{}-recorder", cfg.vehicle.name),
            hz: cfg.recorder.camera_hz,
        });
        Ok(Some(Arc::new(Self {
            kind,
            queue,
            thread: Mutex::new(Some(thread)),
            dir,
            clock,
            camera_width_px: cfg.recorder.camera_width_px,
            camera,
            keyframe_every_s: cfg.recorder.keyframe_every_s,
        })))
    }

    fn ugv(&self) -> Option<MutexGuard<'_, UgvRecording<RecorderQueue>>> {
        match &self.kind {
            Kind::Ugv(r) => Some(lock(r)),
            Kind::Uav(_) => None,
        }
    }

    /// The tap of the UGV's `node`, whose shell takes inputs `I` (carried as `input(I)`),
    /// emits `O` (recorded as `output(&O)`, or left out as the lock-step flow leaves it out)
    /// and shows its core's state `S` as `state(S)` every `keyframe_every_s`.
    pub(crate) fn tap<I: Send + 'static, O: 'static, S: 'static>(
        self: &Arc<Self>,
        node: UgvNode,
        input: fn(I) -> Delivery,
        output: fn(&O) -> Option<UgvOutput>,
        state: fn(S) -> NodeState,
    ) -> CoreTap<I, O, S> {
        let keyframes = self.keyframes();
        let tap: Arc<dyn StepTap<I, O, S>> =
            Arc::new(NodeTap { rec: self.clone(), node, input, output, state, keyframes });
        matches!(self.kind, Kind::Ugv(_)).then_some(tap)
    }

    /// The tap of a UAV's geolocation core, whose every incarnation is built from `setup`:
    /// its steps, and its state every `keyframe_every_s`. `None` on the UGV or a UAV that
    /// does not detect.
    pub(crate) fn geolocation_tap(self: &Arc<Self>, setup: GeoSetup) -> CoreTap<FrameInput, GeoReport, GeoState> {
        let Kind::Uav(r) = &self.kind else { return None };
        lock(r).geolocation.as_ref()?;
        Some(Arc::new(GeoTap { rec: self.clone(), setup, keyframes: self.keyframes() }))
    }

    /// A fresh keyframe schedule at `[recorder] keyframe_every_s`.
    fn keyframes(&self) -> Keyframes {
        Keyframes { every_us: (self.keyframe_every_s * 1e6) as u64, next_us: AtomicU64::new(u64::MAX) }
    }

    /// `delivery` reached a sink of the UGV's wiring at `t_us`.
    pub(crate) fn sink(&self, t_us: u64, delivery: &Delivery) {
        if let Some(mut r) = self.ugv() {
            r.step(t_us, UgvNode::of(delivery), delivery, &[]);
        }
    }

    /// A source outside the UGV's flow injected `out` at `t_us`. The LiDAR's windows and
    /// points are left out: each is recorded as the input of the steps it feeds (mapping, the
    /// emergency brake), and they are most of the bytes.
    pub(crate) fn source(&self, t_us: u64, out: &UgvOutput) {
        if matches!(out, UgvOutput::Lidar(_) | UgvOutput::LidarPoints(_)) {
            return;
        }
        if let Some(mut r) = self.ugv() {
            r.source(t_us, out);
        }
    }

    /// What shows the recorder the UGV's PACMOD frames (`/ugv/pacmod`); `None` on a UAV.
    pub(crate) fn pacmod_frames(self: &Arc<Self>) -> Option<FrameObserver<PacmodFrame>> {
        let rec = self.clone();
        let observer: FrameObserver<PacmodFrame> = Arc::new(move |direction, frame| {
            if let Some(mut r) = rec.ugv() {
                r.pacmod_frame(monotonic_us(), direction, frame);
            }
        });
        matches!(self.kind, Kind::Ugv(_)).then_some(observer)
    }

    /// What shows the recorder a UAV's messages to PX4 (`/<role>/commands`), but for the
    /// link's keepalives (HEARTBEAT, TIMESYNC); `None` on the UGV.
    pub(crate) fn px4_commands(self: &Arc<Self>) -> Option<SentObserver> {
        let rec = self.clone();
        let observer = SentObserver(Arc::new(move |msg: &MavMessage| {
            if matches!(msg, MavMessage::HEARTBEAT(_) | MavMessage::TIMESYNC(_)) {
                return;
            }
            if let Kind::Uav(r) = &rec.kind {
                let u = &mut *lock(r);
                u.views.command(&mut u.w, monotonic_us(), "px4", format!("{msg:?}"));
            }
        }));
        matches!(self.kind, Kind::Uav(_)).then_some(observer)
    }

    /// A log line from `name`, now.
    pub(crate) fn log(&self, level: fg::LogLevel, name: &str, message: String) {
        let now = monotonic_us();
        match &self.kind {
            Kind::Ugv(r) => lock(r).log(now, level, name, message),
            Kind::Uav(r) => {
                let u = &mut *lock(r);
                u.views.log(&mut u.w, now, level, name, message);
            }
        }
    }

    /// A UAV's camera frame: recorded as its view, stamped with its capture time.
    pub(crate) fn camera(&self, header: &ImageHeader, pixels: &[u8]) {
        let Kind::Uav(r) = &self.kind else { return };
        let t_us = from_capture(header.capture_time_ns);
        // Encoded before the lock: the frame's detections are not kept waiting.
        match camera_view(header, pixels, self.camera_width_px, fg::Time::from_ns(self.clock.ns(t_us)), "camera") {
            Ok(view) => {
                let u = &mut *lock(r);
                let channel = u.camera;
                u.w.view(t_us, channel, &view);
            }
            Err(e) => tracing::debug!(error = %e, frame = header.frame_id, "camera frame not recorded"),
        }
    }

    /// A UAV's detections on one frame, drawn over its camera view.
    pub(crate) fn detections(&self, f: &FrameDetections) {
        let Kind::Uav(r) = &self.kind else { return };
        let t_us = from_capture(f.capture_time_ns);
        let boxes: Vec<ViewBox> = f
            .detections
            .iter()
            .map(|d| ViewBox {
                bbox: d.bbox,
                label: match d.label {
                    Some(Label::Victim) => format!("victim {:.2}", d.score),
                    Some(Label::Obstacle) => format!("obstacle {:.2}", d.score),
                    None => format!("class {} {:.2}", d.class, d.score),
                },
                victim: d.label == Some(Label::Victim),
            })
            .collect();
        let a = annotations(&boxes, f.frame_size.0, self.camera_width_px, fg::Time::from_ns(self.clock.ns(t_us)));
        let u = &mut *lock(r);
        let channel = u.detections;
        u.w.view(t_us, channel, &a);
    }

    /// A UAV stands at `pose`, `altitude_m` up, now (the UGV's pose comes from its source).
    fn uav_pose(&self, pose: Pose2, altitude_m: f64) {
        if let Kind::Uav(r) = &self.kind {
            let u = &mut *lock(r);
            u.views.pose(&mut u.w, monotonic_us(), pose, altitude_m);
        }
    }

    /// Write what is queued and finish the current file; its path, if one was open. Later
    /// records are refused.
    pub(crate) fn close(&self) -> Result<Option<PathBuf>, RecordError> {
        match lock(&self.thread).take() {
            Some(thread) => thread.close(),
            None => Ok(None),
        }
    }

    /// The first encoding error since the last call, if any.
    fn take_error(&self) -> Option<String> {
        match &self.kind {
            Kind::Ugv(r) => lock(r).w.take_error(),
            Kind::Uav(r) => lock(r).w.take_error(),
        }
    }
}

/// The vehicle-clock time (microseconds) of a CLOCK_MONOTONIC capture time (nanoseconds).
fn from_capture(capture_ns: u64) -> u64 {
    let age_us = glide_camera::clock::monotonic_ns().saturating_sub(capture_ns) / 1000;
    monotonic_us().saturating_sub(age_us)
}

/// When a core's next keyframe is due: `every_us` after its start, then after each one.
struct Keyframes {
    /// The interval, microseconds (0: none).
    every_us: u64,
    /// When the next is due, microseconds.
    next_us: AtomicU64,
}

impl Keyframes {
    /// The core started at `now_us`.
    fn start(&self, now_us: u64) {
        let next = if self.every_us == 0 { u64::MAX } else { now_us.saturating_add(self.every_us) };
        self.next_us.store(next, Ordering::Relaxed);
    }

    fn due(&self, now_us: u64) -> bool {
        now_us >= self.next_us.load(Ordering::Relaxed)
    }

    /// A keyframe was taken at `now_us`.
    fn taken(&self, now_us: u64) {
        self.next_us.store(now_us.saturating_add(self.every_us), Ordering::Relaxed);
    }
}

/// One UGV node's tap (see [`LiveRecording::tap`]).
struct NodeTap<I, O, S> {
    rec: Arc<LiveRecording>,
    node: UgvNode,
    input: fn(I) -> Delivery,
    output: fn(&O) -> Option<UgvOutput>,
    state: fn(S) -> NodeState,
    keyframes: Keyframes,
}

impl<I: Send, O, S> StepTap<I, O, S> for NodeTap<I, O, S> {
    fn started(&self, now_us: u64) {
        self.keyframes.start(now_us);
        if let Some(mut r) = self.rec.ugv() {
            r.start(now_us, self.node);
        }
    }

    fn step(&self, now_us: u64, input: I, outputs: &[O]) {
        let input = (self.input)(input);
        let outputs: Vec<UgvOutput> = outputs.iter().filter_map(self.output).collect();
        if let Some(mut r) = self.rec.ugv() {
            r.step(now_us, self.node, &input, &outputs);
        }
    }

    fn keyframe_due(&self, now_us: u64) -> bool {
        self.keyframes.due(now_us)
    }

    fn keyframe(&self, now_us: u64, state: S) {
        self.keyframes.taken(now_us);
        let state = (self.state)(state);
        if let Some(mut r) = self.rec.ugv() {
            r.node_keyframe(now_us, &state);
        }
    }
}

/// A UAV's geolocation tap (see [`LiveRecording::geolocation_tap`]).
struct GeoTap {
    rec: Arc<LiveRecording>,
    setup: GeoSetup,
    keyframes: Keyframes,
}

impl GeoTap {
    fn with(&self, f: impl FnOnce(&GeoChannels, &mut Writer<RecorderQueue>)) {
        if let Kind::Uav(r) = &self.rec.kind {
            let u = &mut *lock(r);
            if let Some(channels) = &u.geolocation {
                f(channels, &mut u.w);
            }
        }
    }
}

impl StepTap<FrameInput, GeoReport, GeoState> for GeoTap {
    fn started(&self, now_us: u64) {
        self.keyframes.start(now_us);
        self.with(|c, w| c.started(w, now_us, &self.setup));
    }

    fn step(&self, now_us: u64, input: FrameInput, outputs: &[GeoReport]) {
        self.with(|c, w| c.step(w, now_us, &input, outputs));
    }

    fn keyframe_due(&self, now_us: u64) -> bool {
        self.keyframes.due(now_us)
    }

    fn keyframe(&self, now_us: u64, state: GeoState) {
        self.keyframes.taken(now_us);
        self.with(|c, w| c.keyframe(w, now_us, &self.setup, &state));
    }
}

/// The panel the recorder publishes in `glide status`.
#[derive(Debug, serde::Serialize)]
struct RecorderPanel {
    dir: String,
    messages: u64,
    message_bytes: u64,
    files_finished: u64,
    files_removed: u64,
    views_dropped: u64,
    core_inputs_lost: u64,
}

/// The alarm keys the recorder raises.
const QUOTA_ALARM: &str = "recorder/quota";
const LOST_ALARM: &str = "recorder/core-inputs-lost";
const WRITE_ALARM: &str = "recorder/write";

/// How often the recorder child looks at the recorder's health and a UAV's pose.
const TICK: Duration = Duration::from_millis(100);

/// The recorder child: the supervisor's events as log lines, the recorder's health as the
/// `recorder` panel and its alarms, a UAV's pose from the state board and, given a UAV's
/// `link`, the messages it receives from the fleet as log lines (but for the heartbeats and
/// vehicle states). It runs through the safe state (a hold is what a recording must show).
pub(crate) fn child(rec: Arc<LiveRecording>, board: StateBoard, link: Option<SharedLink>) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        let args = RecorderArgs {
            rec: rec.clone(),
            board: board.clone(),
            link: link.clone(),
            events: ctx.tree().subscribe(),
            alarms: ctx.alarms().clone(),
            panels: ctx.panels().clone(),
        };
        Ok((RecorderActor, args))
    })
    .runs_through_safe_state()
}

/// The recorder child's actor.
pub(crate) struct RecorderActor;

/// What each incarnation starts with.
pub(crate) struct RecorderArgs {
    rec: Arc<LiveRecording>,
    board: StateBoard,
    link: Option<SharedLink>,
    events: tokio::sync::broadcast::Receiver<TreeEvent>,
    alarms: AlarmBoard,
    panels: PanelBoard,
}

/// The running incarnation.
pub(crate) struct RecorderState {
    camera: Option<CameraView>,
    rec: Arc<LiveRecording>,
    board: StateBoard,
    alarms: AlarmBoard,
    panels: PanelBoard,
    ticks: u64,
    timer: ractor::concurrency::JoinHandle<()>,
    events: tokio::task::JoinHandle<()>,
    received: Option<tokio::task::JoinHandle<()>>,
}

/// The recorder child's messages.
#[derive(Debug)]
pub(crate) enum RecorderMsg {
    /// Look at the pose, and at the recorder's health every tenth tick.
    Tick,
}

impl Actor for RecorderActor {
    type Msg = RecorderMsg;
    type State = RecorderState;
    type Arguments = RecorderArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<RecorderMsg>,
        args: RecorderArgs,
    ) -> Result<RecorderState, ActorProcessingErr> {
        let RecorderArgs { rec, board, link, mut events, alarms, panels } = args;
        let timer = myself.send_interval(TICK, || RecorderMsg::Tick);
        let log = rec.clone();
        let events = tokio::spawn(async move {
            use tokio::sync::broadcast::error::RecvError;
            loop {
                match events.recv().await {
                    Ok(event) => {
                        let (level, line) = describe(&event);
                        log.log(level, "supervisor", line);
                    }
                    Err(RecvError::Lagged(n)) => {
                        log.log(fg::LogLevel::Warning, "supervisor", format!("{n} supervisor events not recorded"));
                    }
                    Err(RecvError::Closed) => break,
                }
            }
        });
        let received = link.map(|link| {
            let mut inbox = link.subscribe();
            let log = rec.clone();
            tokio::spawn(async move {
                while let Some(d) = inbox.recv().await {
                    if !keepalive(&d.message) {
                        let line = format!("from the fleet: {} (vehicle {})", wire_kind(&d.message), d.from.0);
                        log.log(fg::LogLevel::Info, "link", line);
                    }
                }
            })
        });
        let camera = match &rec.camera {
            Some(c) => Some(CameraView::start(rec.clone(), c.shm.clone(), c.node_name.clone(), c.hz)?),
            None => None,
        };
        Ok(RecorderState { camera, rec, board, alarms, panels, ticks: 0, timer, events, received })
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<RecorderMsg>,
        st: &mut RecorderState,
    ) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        st.events.abort();
        if let Some(received) = &st.received {
            received.abort();
        }
        st.camera = None;
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<RecorderMsg>,
        RecorderMsg::Tick: RecorderMsg,
        st: &mut RecorderState,
    ) -> Result<(), ActorProcessingErr> {
        if st.camera.as_ref().is_some_and(CameraView::ended) {
            return Err("the camera view's thread ended".into());
        }
        let s = st.board.get();
        st.rec.uav_pose(s.pose, f64::from(s.altitude_m));
        if st.ticks.is_multiple_of(10) {
            report_health(&st.rec, &st.alarms, &st.panels);
        }
        st.ticks += 1;
        Ok(())
    }
}

/// `rec`'s health as the `recorder` panel on `panels` and its alarms on `board`.
fn report_health(rec: &LiveRecording, board: &AlarmBoard, panels: &PanelBoard) {
    let (alarms, stats) = rec.queue.health();
    let panel = RecorderPanel {
        dir: rec.dir.display().to_string(),
        messages: stats.messages,
        message_bytes: stats.message_bytes,
        files_finished: stats.files_finished,
        files_removed: stats.files_removed,
        views_dropped: stats.views_dropped,
        core_inputs_lost: stats.core_inputs_lost,
    };
    panels.publish(CHILD_NAME, &panel);
    let mut quota = false;
    for alarm in alarms {
        match alarm {
            Alarm::QuotaExceeded { used_bytes, quota_bytes } => {
                quota = true;
                let text = format!(
                    "recordings take {used_bytes} bytes of a {quota_bytes}-byte quota even with older files removed: \
                     views are not recorded, core inputs are"
                );
                board.raise(QUOTA_ALARM, Severity::Warning, text);
            }
            Alarm::CoreInputsLost { lost } => {
                let text =
                    format!("{lost} core inputs lost (the recorder's queue overflowed): the file is not replayable");
                board.raise(LOST_ALARM, Severity::Warning, text);
            }
            Alarm::WriteFailed(why) => board.raise(WRITE_ALARM, Severity::Warning, why),
        }
    }
    if !quota {
        board.clear(QUOTA_ALARM);
    }
    if let Some(e) = rec.take_error() {
        board.raise(WRITE_ALARM, Severity::Warning, e);
    }
}

/// A supervisor event as a log line.
fn describe(event: &TreeEvent) -> (fg::LogLevel, String) {
    use fg::LogLevel::{Error, Info, Warning};
    match event {
        TreeEvent::Started { path, incarnation } => (Info, format!("{path} started (incarnation {incarnation})")),
        TreeEvent::Failed { path, cause, restarts } => {
            (Error, format!("{path} failed after {restarts} restarts: {cause}"))
        }
        TreeEvent::Stopped { path } => (Info, format!("{path} stopped")),
        TreeEvent::Escalated { supervisor, cause } => (Error, format!("{supervisor} escalated: {cause}")),
        TreeEvent::SafeStateEngaged { hook } => (Warning, format!("safe state engaged: {hook}")),
        TreeEvent::SafeStateReleased => (Warning, "safe state released by the operator; the tree restarts".to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;

    #[test]
    fn a_quota_that_cannot_be_met_raises_the_alarm_and_the_panel_counts_the_views_not_recorded() {
        let dir = tempfile::tempdir().unwrap();
        let text = format!(
            "[vehicle]\nname = \"uav-search\"\n[recorder]\ndir = {:?}\nquota_bytes = 1\nmax_file_bytes = 1\n",
            dir.path()
        );
        let rec = LiveRecording::open(&VehicleConfig::parse(&text).unwrap(), None).unwrap().unwrap();
        let (board, panels) = (AlarmBoard::new(), PanelBoard::new());
        // The writer is a real thread on a real disk: views until it reports, within a
        // liveness deadline.
        let end = Instant::now() + Duration::from_secs(30);
        let dropped = |p: &PanelBoard| p.snapshot()[CHILD_NAME]["views_dropped"].as_u64().unwrap_or(0);
        loop {
            rec.log(fg::LogLevel::Info, "test", "a view".into());
            report_health(&rec, &board, &panels);
            if board.snapshot().iter().any(|a| a.key == QUOTA_ALARM) && dropped(&panels) > 0 {
                break;
            }
            assert!(Instant::now() < end, "no quota alarm: {:?} {:?}", board.snapshot(), panels.snapshot());
            std::thread::sleep(Duration::from_millis(20));
        }
        let alarm = board.snapshot().into_iter().find(|a| a.key == QUOTA_ALARM).unwrap();
        assert_eq!(alarm.severity, Severity::Warning);
        assert!(alarm.message.contains("views are not recorded"), "{}", alarm.message);
        rec.close().unwrap();
    }
}
