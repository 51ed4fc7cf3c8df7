//! `glide sim --mcap FILE`: the lock-step mission's flight recording.
//!
//! Core inputs (postcard, replayed by `glide replay`): the flow's setup once, then every
//! delivery each node handled with its outputs, one channel per node, every output the
//! sources injected, and every keyframe interval (10 s of simulated time by default) the
//! state of every node, between two deliveries. Views (Foxglove JSON): the UGV's pose, transform and GNSS fix, the
//! plan, the planning window at 1 Hz, the victims, and logs. Log times are simulated time
//! from [`SIM_EPOCH_UTC_NS`] (2025-01-01T00:00:00Z).

use std::path::Path;
use std::sync::{Arc, Mutex};

use glide_messages::local::PlanStatus;
use glide_messages::{Point2, Pose2, WireMessage};
use glide_recorder::foxglove::{self as fg, WellKnown};
use glide_recorder::metadata::CLOCK;
use glide_recorder::{codec, ChannelId, ChannelSpec, FileMetadata, RecordError, Recorder, RecorderConfig};
use glide_roles::ugv::{Delivery, UgvFlow, UgvNode, UgvOutput};
use glide_sim::record::{FlowSetup, FlowTap, Keyframe};

/// The UTC instant simulated time 0 is recorded at, nanoseconds since the Unix epoch.
pub(crate) const SIM_EPOCH_UTC_NS: u64 = 1_735_689_600_000_000_000;

/// The core-input channel of the flow's setup.
pub(crate) const SETUP_TOPIC: &str = "/ugv/core/setup";
/// The core-input channel of the sources' outputs.
pub(crate) const SOURCES_TOPIC: &str = "/ugv/core/sources";
/// The core-input channel of the flow's keyframes ([`Keyframe`]).
pub(crate) const KEYFRAME_TOPIC: &str = "/ugv/core/keyframe";
/// The Rust types the core-input channels carry, as their schemas name them.
pub(crate) const SETUP_TYPE: &str = "glide_sim::record::FlowSetup";
pub(crate) const STEP_TYPE: &str = "glide_sim::record::CoreStep";
pub(crate) const SOURCE_TYPE: &str = "glide_sim::record::SourceOutput";
pub(crate) const KEYFRAME_TYPE: &str = "glide_sim::record::Keyframe";

/// The core-input channel of `node`.
pub(crate) fn node_topic(node: UgvNode) -> String {
    let name = match node {
        UgvNode::Mapping => "mapping",
        UgvNode::Planner => "planner",
        UgvNode::Ordering => "ordering",
        UgvNode::ScoutTasking => "scout_tasking",
        UgvNode::Tracking => "tracking",
        UgvNode::Recovery => "recovery",
        UgvNode::EmergencyBrake => "emergency_brake",
        UgvNode::DriveByWire => "drive_by_wire",
        UgvNode::GridService => "grid_service",
        UgvNode::Progress => "progress",
        UgvNode::Link => "link",
    };
    format!("/ugv/core/{name}")
}

/// A [`glide_sim::record::CoreStep`] encoded from references, so that the step is not copied (the same
/// fields in the same order: it decodes as a `CoreStep`).
#[derive(serde::Serialize)]
struct StepRef<'a> {
    t_us: u64,
    input: &'a Delivery,
    outputs: &'a [UgvOutput],
}

/// A [`glide_sim::record::SourceOutput`] encoded from a reference.
#[derive(serde::Serialize)]
struct SourceRef<'a> {
    t_us: u64,
    output: &'a UgvOutput,
}

/// The views' rates, per second of simulated time.
const POSE_HZ: f64 = 10.0;
const FIX_HZ: f64 = 2.0;
const GRID_HZ: f64 = 1.0;

struct Channels {
    setup: ChannelId,
    nodes: Vec<ChannelId>,
    sources: ChannelId,
    keyframe: ChannelId,
    pose: ChannelId,
    transform: ChannelId,
    fix: ChannelId,
    plan: ChannelId,
    grid: ChannelId,
    victims: ChannelId,
    log: ChannelId,
}

/// A rate limit in simulated time.
#[derive(Default)]
struct Every {
    next_us: u64,
}

impl Every {
    fn due(&mut self, t_us: u64, hz: f64) -> bool {
        if t_us < self.next_us {
            return false;
        }
        self.next_us = t_us + (1e6 / hz) as u64;
        true
    }
}

struct State {
    rec: Recorder,
    /// The keyframe interval, microseconds of simulated time (`None`: no keyframes).
    keyframe_every_us: Option<u64>,
    ch: Channels,
    /// The fleet datum: latitude, longitude (degrees), altitude (metres).
    datum: (f64, f64, f64),
    buf: Vec<u8>,
    error: Option<String>,
    pose_every: Every,
    fix_every: Every,
    grid_every: Every,
    grid: Option<glide_messages::local::GridUpdate>,
    victims: Vec<Point2>,
    reached: Vec<Point2>,
}

/// The flight recording of one lock-step mission (cheap to clone: the tap and the caller
/// share it).
#[derive(Clone)]
pub(crate) struct McapTap {
    state: Arc<Mutex<State>>,
}

impl McapTap {
    /// A recording at `path` of a mission built from `setup`, whose vehicle file reads
    /// `config_text`, around `datum` (latitude, longitude degrees, altitude metres), with a
    /// keyframe every `keyframe_every_us` of simulated time (`None`: none).
    pub(crate) fn create(
        path: &Path,
        setup: &FlowSetup,
        config_text: &str,
        datum: (f64, f64, f64),
        keyframe_every_us: Option<u64>,
    ) -> Result<Self, RecordError> {
        let metadata = FileMetadata::new()
            .vehicle("ugv", "ugv", config_text)
            .datum(datum.0, datum.1, datum.2)
            .record(CLOCK, [("clock", "simulated".to_owned()), ("epoch_utc_ns", SIM_EPOCH_UTC_NS.to_string())]);
        let cfg = RecorderConfig { sync_chunks: false, ..RecorderConfig::default() };
        let mut rec = Recorder::single_file(path, cfg, metadata)?;
        let ch = Channels {
            setup: rec.channel(ChannelSpec::core_input(SETUP_TOPIC, SETUP_TYPE)),
            nodes: UgvNode::ALL
                .iter()
                .map(|&n| rec.channel(ChannelSpec::core_input(node_topic(n), STEP_TYPE)))
                .collect(),
            sources: rec.channel(ChannelSpec::core_input(SOURCES_TOPIC, SOURCE_TYPE)),
            keyframe: rec.channel(ChannelSpec::core_input(KEYFRAME_TOPIC, KEYFRAME_TYPE)),
            pose: rec.channel(WellKnown::PoseInFrame.channel("/ugv/pose")),
            transform: rec.channel(WellKnown::FrameTransform.channel("/ugv/transform")),
            fix: rec.channel(WellKnown::LocationFix.channel("/ugv/fix")),
            plan: rec.channel(WellKnown::SceneUpdate.channel("/ugv/plan")),
            grid: rec.channel(WellKnown::Grid.channel("/ugv/grid")),
            victims: rec.channel(WellKnown::SceneUpdate.channel("/ugv/victims")),
            log: rec.channel(WellKnown::Log.channel("/ugv/log")),
        };
        let mut state = State {
            rec,
            keyframe_every_us,
            ch,
            datum,
            buf: Vec::new(),
            error: None,
            pose_every: Every::default(),
            fix_every: Every::default(),
            grid_every: Every::default(),
            grid: None,
            victims: Vec::new(),
            reached: Vec::new(),
        };
        let bytes = codec::encode(setup)
            .map_err(|e| RecordError::Io { path: path.to_owned(), source: std::io::Error::other(e.to_string()) })?;
        state.rec.write(SIM_EPOCH_UTC_NS, state.ch.setup, &bytes)?;
        Ok(Self { state: Arc::new(Mutex::new(state)) })
    }

    /// Finish the file; the first error the recording met, if any.
    pub(crate) fn finish(&self) -> Result<(), String> {
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = s.error.take() {
            return Err(e);
        }
        s.rec.finish().map(|_| ()).map_err(|e| e.to_string())
    }

    /// Messages and message bytes written so far.
    pub(crate) fn written(&self) -> (u64, u64) {
        let s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        (s.rec.stats().messages, s.rec.stats().message_bytes)
    }
}

fn ns(t_us: u64) -> u64 {
    SIM_EPOCH_UTC_NS + t_us * 1000
}

impl State {
    fn core<T: serde::Serialize>(&mut self, t_us: u64, channel: ChannelId, value: &T) {
        if let Err(e) = codec::encode_into(value, &mut self.buf) {
            self.error.get_or_insert(e.to_string());
            return;
        }
        if let Err(e) = self.rec.write(ns(t_us), channel, &self.buf) {
            self.error.get_or_insert(e.to_string());
        }
    }

    fn view<T: serde::Serialize>(&mut self, t_us: u64, channel: ChannelId, value: &T) {
        self.buf.clear();
        if let Err(e) = serde_json::to_writer(&mut self.buf, value) {
            self.error.get_or_insert(e.to_string());
            return;
        }
        if let Err(e) = self.rec.write(ns(t_us), channel, &self.buf) {
            self.error.get_or_insert(e.to_string());
        }
    }

    fn log(&mut self, t_us: u64, level: fg::LogLevel, name: &str, message: String) {
        let log = fg::Log {
            timestamp: fg::Time::from_ns(ns(t_us)),
            level,
            message,
            name: name.to_owned(),
            file: String::new(),
            line: 0,
        };
        self.view(t_us, self.ch.log, &log);
    }

    fn pose_views(&mut self, t_us: u64, pose: Pose2) {
        let stamp = fg::Time::from_ns(ns(t_us));
        if self.pose_every.due(t_us, POSE_HZ) {
            let p = fg::PoseInFrame {
                timestamp: stamp,
                frame_id: "enu".into(),
                pose: fg::Pose::planar(pose.x, pose.y, pose.heading_rad),
            };
            self.view(t_us, self.ch.pose, &p);
            let tf = fg::FrameTransform {
                timestamp: stamp,
                parent_frame_id: "enu".into(),
                child_frame_id: "ugv".into(),
                translation: fg::Vector3 { x: pose.x, y: pose.y, z: 0.0 },
                rotation: fg::Quaternion::yaw(pose.heading_rad),
            };
            self.view(t_us, self.ch.transform, &tf);
        }
        if self.fix_every.due(t_us, FIX_HZ) {
            // A local tangent plane at the datum: centimetres over the few hundred metres of a
            // mission, enough for a map panel.
            const A: f64 = 6_378_137.0;
            const E2: f64 = 6.694_379_990_14e-3;
            let (lat_deg, lon_deg, alt_m) = self.datum;
            let lat = lat_deg.to_radians();
            let w = (1.0 - E2 * lat.sin().powi(2)).sqrt();
            let (north_r, east_r) = (A * (1.0 - E2) / w.powi(3), A / w * lat.cos());
            let fix = fg::LocationFix {
                timestamp: stamp,
                frame_id: "ugv".into(),
                latitude: lat_deg + (pose.y / north_r).to_degrees(),
                longitude: lon_deg + (pose.x / east_r).to_degrees(),
                altitude: alt_m,
                position_covariance: [0.0; 9],
                position_covariance_type: 0,
            };
            self.view(t_us, self.ch.fix, &fix);
        }
    }

    fn grid_view(&mut self, t_us: u64) {
        let Some(g) = &self.grid else { return };
        let geo = g.geometry;
        let grid = fg::Grid {
            timestamp: fg::Time::from_ns(ns(t_us)),
            frame_id: "enu".into(),
            pose: fg::Pose::planar(geo.origin.x, geo.origin.y, 0.0),
            column_count: geo.width,
            cell_size: fg::CellSize { x: geo.resolution_m, y: geo.resolution_m },
            row_stride: geo.width,
            cell_stride: 1,
            fields: vec![fg::PackedElementField { name: "state".into(), offset: 0, numeric_type: fg::UINT8 }],
            data: fg::base64(&g.cells),
        };
        self.view(t_us, self.ch.grid, &grid);
    }

    fn victims_view(&mut self, t_us: u64) {
        let stamp = fg::Time::from_ns(ns(t_us));
        let sphere = |p: &Point2, reached: bool| fg::SpherePrimitive {
            pose: fg::Pose::planar(p.x, p.y, 0.0),
            size: fg::Vector3 { x: 1.0, y: 1.0, z: 1.0 },
            color: if reached {
                fg::Color { r: 0.2, g: 0.8, b: 0.2, a: 1.0 }
            } else {
                fg::Color { r: 0.9, g: 0.1, b: 0.1, a: 1.0 }
            },
        };
        let spheres =
            self.victims.iter().map(|v| sphere(v, self.reached.iter().any(|r| r.distance(*v) < 1.0))).collect();
        let update = fg::SceneUpdate {
            deletions: Vec::new(),
            entities: vec![fg::SceneEntity {
                timestamp: stamp,
                frame_id: "enu".into(),
                id: "victims".into(),
                lifetime: fg::Time::default(),
                frame_locked: false,
                spheres,
                lines: Vec::new(),
                texts: Vec::new(),
            }],
        };
        self.view(t_us, self.ch.victims, &update);
    }

    fn plan_view(&mut self, t_us: u64, plan: &glide_messages::local::Plan) {
        let line = fg::LinePrimitive {
            line_type: 0,
            pose: fg::Pose::default(),
            thickness: 0.3,
            scale_invariant: false,
            points: plan.poses.iter().map(|p| fg::Vector3 { x: p.x, y: p.y, z: 0.1 }).collect(),
            color: fg::Color { r: 0.1, g: 0.4, b: 1.0, a: 1.0 },
        };
        let update = fg::SceneUpdate {
            deletions: Vec::new(),
            entities: vec![fg::SceneEntity {
                timestamp: fg::Time::from_ns(ns(t_us)),
                frame_id: "enu".into(),
                id: "plan".into(),
                lifetime: fg::Time::default(),
                frame_locked: false,
                spheres: Vec::new(),
                lines: vec![line],
                texts: Vec::new(),
            }],
        };
        self.view(t_us, self.ch.plan, &update);
        let level = match plan.status {
            PlanStatus::NoPath | PlanStatus::Unreachable => fg::LogLevel::Warning,
            _ => fg::LogLevel::Info,
        };
        let message = format!(
            "plan {}: {:?} to ({:.1}, {:.1}), {:.1} m",
            plan.seq,
            plan.status,
            plan.goal.x,
            plan.goal.y,
            plan.length_m()
        );
        self.log(t_us, level, "planner", message);
    }

    /// The views of what `node` emitted for `input`.
    fn views(&mut self, t_us: u64, input: &Delivery, outputs: &[UgvOutput]) {
        match input {
            Delivery::Ordering(glide_ordering::node::OrderingMsg::Victims(v)) => {
                self.victims = v.clone();
                self.victims_view(t_us);
            }
            Delivery::VictimReached(a) => {
                self.reached.push(a.victim);
                self.victims_view(t_us);
                let message =
                    format!("victim at ({:.1}, {:.1}) reached from {:.1} m", a.victim.x, a.victim.y, a.standoff_m);
                self.log(t_us, fg::LogLevel::Info, "tracking", message);
            }
            Delivery::VictimUnreachable(v) => {
                let message = format!("victim at ({:.1}, {:.1}) given up: unreachable", v.x, v.y);
                self.log(t_us, fg::LogLevel::Warning, "planner", message);
            }
            Delivery::Link(msg) => {
                self.log(t_us, fg::LogLevel::Info, "link", format!("to the fleet: {}", wire_kind(msg)))
            }
            _ => {}
        }
        for out in outputs {
            match out {
                UgvOutput::Plan(plan) => self.plan_view(t_us, plan),
                UgvOutput::Grid(g) => self.grid = Some(g.clone()),
                UgvOutput::Recovery { step, .. } if step.replan || step.blocked.is_some() => {
                    let what = if step.replan { "recovery done: replan" } else { "immobilised: blocking area marked" };
                    self.log(t_us, fg::LogLevel::Warning, "recovery", what.to_owned());
                }
                _ => {}
            }
        }
        if self.grid.is_some() && self.grid_every.due(t_us, GRID_HZ) {
            self.grid_view(t_us);
        }
    }
}

/// A wire message's kind, for a log line.
fn wire_kind(msg: &WireMessage) -> String {
    let debug = format!("{msg:?}");
    debug.split(['(', ' ', '{']).next().unwrap_or_default().to_owned()
}

impl FlowTap for McapTap {
    fn step(&mut self, now_us: u64, node: UgvNode, input: &Delivery, outputs: &[UgvOutput]) {
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let channel = s.ch.nodes[node as usize];
        s.core(now_us, channel, &StepRef { t_us: now_us, input, outputs });
        s.views(now_us, input, outputs);
    }

    fn source(&mut self, now_us: u64, out: &UgvOutput) {
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let channel = s.ch.sources;
        s.core(now_us, channel, &SourceRef { t_us: now_us, output: out });
        match out {
            UgvOutput::Pose { pose, .. } => s.pose_views(now_us, *pose),
            UgvOutput::Fleet(msg) => {
                let message = format!("from the fleet: {}", wire_kind(msg));
                s.log(now_us, fg::LogLevel::Info, "link", message);
            }
            _ => {}
        }
    }

    fn keyframe_every_us(&self) -> Option<u64> {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).keyframe_every_us
    }

    fn keyframe(&mut self, now_us: u64, flow: &UgvFlow) {
        let keyframe = Keyframe { t_us: now_us, flow: flow.snapshot() };
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let channel = s.ch.keyframe;
        s.core(now_us, channel, &keyframe);
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::Pose2;
    use glide_sim::record::{CoreStep, SourceOutput};

    use super::*;

    #[test]
    fn a_step_written_from_references_decodes_as_a_core_step() {
        let input = Delivery::Planner(glide_planner::core::PlannerInput::Pose(Pose2::new(1.0, 2.0, 0.5)));
        let outputs = vec![UgvOutput::KnownVictims(vec![Point2::new(3.0, 4.0)])];
        let bytes = codec::encode(&StepRef { t_us: 7, input: &input, outputs: &outputs }).unwrap();
        let step: CoreStep = codec::decode(&bytes).unwrap();
        assert_eq!(step.t_us, 7);
        assert_eq!(codec::encode(&step.input).unwrap(), codec::encode(&input).unwrap());
        assert_eq!(codec::encode(&step.outputs).unwrap(), codec::encode(&outputs).unwrap());
        let out = UgvOutput::Pose { pose: Pose2::new(1.0, f64::NAN, 0.0), speed_mps: -0.0 };
        let source: SourceOutput =
            codec::decode(&codec::encode(&SourceRef { t_us: 9, output: &out }).unwrap()).unwrap();
        assert_eq!(codec::encode(&source.output).unwrap(), codec::encode(&out).unwrap());
    }
}
