//! The UGV's recording: the core-input channels `glide replay` feeds back through the
//! cores (the flow's setup, every step of every node, the sources' outputs, the nodes'
//! starts, keyframes of the whole flow or, live, of each node) and the UGV's own views (the
//! plan, the planning window, the victims, on a live vehicle its PACMOD frames), next to the
//! [`VehicleViews`].

use glide_drive_by_wire::bus::Direction;
use glide_drive_by_wire::codec::{self as pacmod, PacmodFrame};
use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::{Point2, WireMessage};
use glide_recorder::foxglove::{self as fg, WellKnown};
use glide_recorder::{ChannelId, ChannelSpec, Recorder};
use glide_roles::ugv::{Delivery, NodeState, UgvNode, UgvOutput};
use glide_sim::record::{CoreStart, FlowSetup, Keyframe};

use super::views::{self, Datum, Every, VehicleViews};
use super::writer::{Output, Writer};

/// The core-input channel of the flow's setup.
pub(crate) const SETUP_TOPIC: &str = "/ugv/core/setup";
/// The core-input channel of the sources' outputs.
pub(crate) const SOURCES_TOPIC: &str = "/ugv/core/sources";
/// The core-input channel of the flow's keyframes ([`Keyframe`]).
pub(crate) const KEYFRAME_TOPIC: &str = "/ugv/core/keyframe";
/// The core-input channel of a live vehicle's node keyframes
/// ([`glide_sim::record::NodeKeyframe`]).
pub(crate) const NODE_KEYFRAME_TOPIC: &str = "/ugv/core/node_keyframe";
/// The core-input channel of the nodes' starts ([`CoreStart`]).
pub(crate) const STARTS_TOPIC: &str = "/ugv/core/starts";
/// The Rust types the core-input channels carry, as their schemas name them.
pub(crate) const SETUP_TYPE: &str = "glide_sim::record::FlowSetup";
pub(crate) const STEP_TYPE: &str = "glide_sim::record::CoreStep";
pub(crate) const SOURCE_TYPE: &str = "glide_sim::record::SourceOutput";
pub(crate) const KEYFRAME_TYPE: &str = "glide_sim::record::Keyframe";
pub(crate) const NODE_KEYFRAME_TYPE: &str = "glide_sim::record::NodeKeyframe";
pub(crate) const START_TYPE: &str = "glide_sim::record::CoreStart";

/// A live UGV's view of every PACMOD frame its drive-by-wire sends and receives.
pub(crate) const PACMOD_TOPIC: &str = "/ugv/pacmod";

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

/// A [`glide_sim::record::CoreStep`] encoded from references, so that the step is not
/// copied (the same fields in the same order: it decodes as a `CoreStep`).
#[derive(serde::Serialize)]
struct StepRef<'a> {
    t_us: u64,
    input: &'a Delivery,
    outputs: &'a [UgvOutput],
}

/// A [`glide_sim::record::NodeKeyframe`] encoded from a reference.
#[derive(serde::Serialize)]
struct NodeKeyframeRef<'a> {
    t_us: u64,
    state: &'a NodeState,
}

/// A [`glide_sim::record::SourceOutput`] encoded from a reference.
#[derive(serde::Serialize)]
struct SourceRef<'a> {
    t_us: u64,
    output: &'a UgvOutput,
}

/// The planning window's view rate, per second of mission time.
const GRID_HZ: f64 = 1.0;

struct Channels {
    setup: ChannelId,
    nodes: Vec<ChannelId>,
    sources: ChannelId,
    keyframe: ChannelId,
    node_keyframe: ChannelId,
    starts: ChannelId,
    plan: ChannelId,
    grid: ChannelId,
    victims: ChannelId,
}

/// The UGV's recording onto `O` (see the module docs).
pub(crate) struct UgvRecording<O> {
    /// The records' encoder.
    pub(crate) w: Writer<O>,
    /// The common views.
    pub(crate) views: VehicleViews,
    ch: Channels,
    /// `/ugv/pacmod`, on a live vehicle.
    pacmod: Option<ChannelId>,
    grid_every: Every,
    grid: Option<glide_messages::local::GridUpdate>,
    victims: Vec<Point2>,
    reached: Vec<Point2>,
}

/// Register the UGV's channels on `rec`; [`UgvRecording::new`] writes onto them.
pub(crate) fn register(rec: &mut Recorder, datum: Datum) -> (UgvChannels, VehicleViews) {
    let ch = Channels {
        // Latched: each rotated file of a live vehicle holds the setup its cores need.
        setup: rec.channel(ChannelSpec::core_input(SETUP_TOPIC, SETUP_TYPE).latched()),
        nodes: UgvNode::ALL.iter().map(|&n| rec.channel(ChannelSpec::core_input(node_topic(n), STEP_TYPE))).collect(),
        sources: rec.channel(ChannelSpec::core_input(SOURCES_TOPIC, SOURCE_TYPE)),
        keyframe: rec.channel(ChannelSpec::core_input(KEYFRAME_TOPIC, KEYFRAME_TYPE)),
        node_keyframe: rec.channel(ChannelSpec::core_input(NODE_KEYFRAME_TOPIC, NODE_KEYFRAME_TYPE)),
        starts: rec.channel(ChannelSpec::core_input(STARTS_TOPIC, START_TYPE)),
        plan: rec.channel(WellKnown::SceneUpdate.channel("/ugv/plan")),
        grid: rec.channel(WellKnown::Grid.channel("/ugv/grid")),
        victims: rec.channel(WellKnown::SceneUpdate.channel("/ugv/victims")),
    };
    (UgvChannels(ch), VehicleViews::register(rec, "ugv", datum))
}

/// Register a live UGV's PACMOD frames' view on `rec`.
pub(crate) fn register_pacmod(rec: &mut Recorder) -> ChannelId {
    rec.channel(WellKnown::Log.channel(PACMOD_TOPIC))
}

/// The UGV's channels, registered on a recorder.
pub(crate) struct UgvChannels(Channels);

impl<O: Output> UgvRecording<O> {
    /// Records onto `w`, on the channels [`register`] gave.
    pub(crate) fn new(w: Writer<O>, (channels, views): (UgvChannels, VehicleViews)) -> Self {
        Self {
            w,
            views,
            ch: channels.0,
            pacmod: None,
            grid_every: Every::default(),
            grid: None,
            victims: Vec::new(),
            reached: Vec::new(),
        }
    }

    /// The same recording, with the PACMOD frames' view (a live vehicle's, registered with
    /// [`register_pacmod`]).
    pub(crate) fn with_pacmod(mut self, channel: ChannelId) -> Self {
        self.pacmod = Some(channel);
        self
    }

    /// A PACMOD frame crossed the bus at `t_us`.
    pub(crate) fn pacmod_frame(&mut self, t_us: u64, direction: Direction, frame: &PacmodFrame) {
        if let Some(channel) = self.pacmod {
            let (level, message) = pacmod_line(direction, frame);
            views::line(&mut self.w, channel, t_us, level, "pacmod", message);
        }
    }

    /// The flow's setup at `t_us` (the first core input).
    pub(crate) fn setup(&mut self, t_us: u64, setup: &FlowSetup) {
        self.w.core(t_us, self.ch.setup, setup);
    }

    /// `node` handled `input` at `t_us` and emitted `outputs`.
    pub(crate) fn step(&mut self, t_us: u64, node: UgvNode, input: &Delivery, outputs: &[UgvOutput]) {
        self.w.core(t_us, self.ch.nodes[node as usize], &StepRef { t_us, input, outputs });
        self.step_views(t_us, input, outputs);
    }

    /// A source outside the flow injected `out` at `t_us`.
    pub(crate) fn source(&mut self, t_us: u64, out: &UgvOutput) {
        self.w.core(t_us, self.ch.sources, &SourceRef { t_us, output: out });
        match out {
            UgvOutput::Pose { pose, .. } => self.views.pose(&mut self.w, t_us, *pose, 0.0),
            UgvOutput::Fleet(msg) => {
                let message = format!("from the fleet: {}", wire_kind(msg));
                self.log(t_us, fg::LogLevel::Info, "link", message);
            }
            _ => {}
        }
    }

    /// `node` started afresh at `t_us`.
    pub(crate) fn start(&mut self, t_us: u64, node: UgvNode) {
        self.w.core(t_us, self.ch.starts, &CoreStart { t_us, node });
    }

    /// The state of every node at `keyframe.t_us`.
    pub(crate) fn keyframe(&mut self, keyframe: &Keyframe) {
        self.w.core(keyframe.t_us, self.ch.keyframe, keyframe);
    }

    /// One node's `state` after its step at `t_us` (a live vehicle's).
    pub(crate) fn node_keyframe(&mut self, t_us: u64, state: &NodeState) {
        self.w.core(t_us, self.ch.node_keyframe, &NodeKeyframeRef { t_us, state });
    }

    /// A log line from `name` at `t_us`.
    pub(crate) fn log(&mut self, t_us: u64, level: fg::LogLevel, name: &str, message: String) {
        self.views.log(&mut self.w, t_us, level, name, message);
    }

    fn grid_view(&mut self, t_us: u64) {
        let Some(g) = &self.grid else { return };
        let geo = g.geometry;
        let grid = fg::Grid {
            timestamp: self.w.stamp(t_us),
            frame_id: "enu".into(),
            pose: fg::Pose::planar(geo.origin.x, geo.origin.y, 0.0),
            column_count: geo.width,
            cell_size: fg::CellSize { x: geo.resolution_m, y: geo.resolution_m },
            row_stride: geo.width,
            cell_stride: 1,
            fields: vec![fg::PackedElementField { name: "state".into(), offset: 0, numeric_type: fg::UINT8 }],
            data: fg::base64(&g.cells),
        };
        self.w.view(t_us, self.ch.grid, &grid);
    }

    fn victims_view(&mut self, t_us: u64) {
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
                timestamp: self.w.stamp(t_us),
                frame_id: "enu".into(),
                id: "victims".into(),
                lifetime: fg::Time::default(),
                frame_locked: false,
                spheres,
                lines: Vec::new(),
                texts: Vec::new(),
            }],
        };
        self.w.view(t_us, self.ch.victims, &update);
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
                timestamp: self.w.stamp(t_us),
                frame_id: "enu".into(),
                id: "plan".into(),
                lifetime: fg::Time::default(),
                frame_locked: false,
                spheres: Vec::new(),
                lines: vec![line],
                texts: Vec::new(),
            }],
        };
        self.w.view(t_us, self.ch.plan, &update);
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

    /// The views of what a node emitted for `input`.
    fn step_views(&mut self, t_us: u64, input: &Delivery, outputs: &[UgvOutput]) {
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
            Delivery::DriveByWire(c) => self.views.command(&mut self.w, t_us, "drive-by-wire", command_line(c)),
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

/// A drive command as a log line.
fn command_line(c: &ControlCommand) -> String {
    format!(
        "speed {:.2} m/s, road-wheel angle {:.3} rad, brake {:.2}",
        c.target_speed_mps, c.road_wheel_angle_rad, c.brake
    )
}

/// A PACMOD frame as a log line: the way it went, its candump spelling and what it decodes
/// to (a frame the codec does not know is a warning).
fn pacmod_line(direction: Direction, frame: &PacmodFrame) -> (fg::LogLevel, String) {
    let way = match direction {
        Direction::Sent => "tx",
        Direction::Received => "rx",
    };
    match pacmod::decode(frame) {
        Ok(m) => (fg::LogLevel::Info, format!("{way} {frame} {m:?}")),
        Err(e) => (fg::LogLevel::Warning, format!("{way} {frame} not decoded: {e}")),
    }
}

/// A wire message's kind, for a log line.
pub(crate) fn wire_kind(msg: &WireMessage) -> String {
    let debug = format!("{msg:?}");
    debug.split(['(', ' ', '{']).next().unwrap_or_default().to_owned()
}

#[cfg(test)]
mod tests {
    use glide_messages::Pose2;
    use glide_recorder::codec;
    use glide_sim::record::{CoreStep, NodeKeyframe, SourceOutput};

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
        let planner = glide_planner::core::PlannerCore::new(Default::default(), &Default::default());
        let state = NodeState::Planner { state: planner.snapshot(), plan_seq: 4 };
        let kf: NodeKeyframe =
            codec::decode(&codec::encode(&NodeKeyframeRef { t_us: 11, state: &state }).unwrap()).unwrap();
        assert!(matches!((kf.t_us, kf.state), (11, NodeState::Planner { plan_seq: 4, .. })));
    }

    #[test]
    fn a_pacmod_frame_is_logged_with_its_way_its_bytes_and_what_it_decodes_to() {
        let cmd = pacmod::PedalCmd { pedal: pacmod::Pedal::Brake, flags: Default::default(), ratio: 0.5 };
        let frame = cmd.encode().unwrap();
        let (level, line) = pacmod_line(Direction::Sent, &frame);
        assert_eq!(level, fg::LogLevel::Info);
        assert!(line.starts_with(&format!("tx {frame} PedalCmd(")), "{line}");
        assert!(line.contains("Brake"), "{line}");
        let unknown = PacmodFrame::new(0x7AB, &[1, 2]).unwrap();
        let (level, line) = pacmod_line(Direction::Received, &unknown);
        assert_eq!(level, fg::LogLevel::Warning);
        assert!(line.starts_with("rx 7AB#0102 not decoded"), "{line}");
    }
}
