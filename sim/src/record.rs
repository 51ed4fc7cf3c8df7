//! What the lock-step mission shows a recorder, and what replay needs to rebuild its flow.
//!
//! [`TappedFlow`] wraps the UGV's flow for the executor: every delivery a node handles is
//! shown to a [`FlowTap`] with the time, the node and the outputs it emitted (a
//! [`CoreStep`]), and every output a source outside the flow injects (the pose, the LiDAR,
//! the fleet link, the mission's start) is shown as it is routed. [`FlowSetup`] is
//! everything the flow is built from, so that [`crate::replay`] builds the same one.
//!
//! Every [`FlowTap::keyframe_every_us`] of simulated time the tap is also shown the state
//! of every node ([`FlowTap::keyframe`], a [`Keyframe`]), between two deliveries: before
//! the first delivery handled at or after the keyframe's due time, so that every
//! [`CoreStep`] shown before it came earlier and every one after it later. A replay may
//! start there instead of at the setup.

use glide_mapping::evidence::Source;
use glide_messages::area::AreaError;
use glide_messages::{Area, Point2, VehicleId};
use glide_roles::lockstep::Flow;
use glide_roles::ugv::{Delivery, NodeState, UgvConfig, UgvFlow, UgvFlowState, UgvNode, UgvOutput};
use glide_roles::Edge;
use serde::{Deserialize, Serialize};

/// Sees the flow's traffic (see the module docs).
pub trait FlowTap {
    /// `node` handled `input` at `now_us` and emitted `outputs`, in order.
    fn step(&mut self, now_us: u64, node: UgvNode, input: &Delivery, outputs: &[UgvOutput]);
    /// A source outside the flow injected `out` at `now_us`.
    fn source(&mut self, now_us: u64, out: &UgvOutput);
    /// How often, in microseconds of simulated time, the tap wants the flow's state
    /// ([`FlowTap::keyframe`]); `None` (the default): never.
    fn keyframe_every_us(&self) -> Option<u64> {
        None
    }
    /// The flow stands as `flow` at `now_us`, between two deliveries: the next delivery
    /// shown to [`FlowTap::step`] is the first one it handles from this state.
    fn keyframe(&mut self, now_us: u64, flow: &UgvFlow) {
        let _ = (now_us, flow);
    }
}

/// The default keyframe interval: 10 s of simulated time.
pub const KEYFRAME_EVERY_US: u64 = 10_000_000;

/// The state of every node of the flow at one instant between deliveries: a core-input
/// record. A flow built from the recording's [`FlowSetup`] and given this state
/// ([`UgvFlow::restore`]) handles the deliveries recorded after it as the recorded one did.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Keyframe {
    /// When, microseconds of simulated time (the time of the first delivery after it).
    pub t_us: u64,
    /// Every node's state.
    pub flow: UgvFlowState,
}

/// One core's state after one of its steps on a live vehicle, where each actor shell
/// records its own node's ([`glide_roles::ugv::NodeState`]): a core-input record. A replay
/// of a file that starts after the mission did takes that node up there; a later one is
/// compared with the replayed node's state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeKeyframe {
    /// When, microseconds of the vehicle's clock (the time of the step it follows).
    pub t_us: u64,
    /// The node's state.
    pub state: NodeState,
}

/// One delivery a node handled, with what it emitted: a core-input record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CoreStep {
    /// When, microseconds of simulated time.
    pub t_us: u64,
    /// The input.
    pub input: Delivery,
    /// What the node emitted for it, in order.
    pub outputs: Vec<UgvOutput>,
}

/// A node started afresh (a live vehicle's actor started or restarted; its core starts from
/// the setup's initial state): a core-input record. Replay starts that node afresh too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CoreStart {
    /// When, microseconds of the vehicle's clock.
    pub t_us: u64,
    /// The node.
    pub node: UgvNode,
}

/// An output a source outside the flow injected: a core-input record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SourceOutput {
    /// When, microseconds of simulated time.
    pub t_us: u64,
    /// The output.
    pub output: UgvOutput,
}

/// Map content the mission puts into the vehicle's map before it starts (the *GT*
/// setting's whole world), as polygons.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MapPrior {
    /// Known free.
    pub free: Vec<Vec<Point2>>,
    /// Known obstacles.
    pub obstacles: Vec<Vec<Point2>>,
}

/// Everything the UGV's flow is built from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlowSetup {
    /// The cores' settings (the planner's λ as the trial ran).
    pub cores: UgvConfig,
    /// This vehicle.
    pub me: VehicleId,
    /// Its boot epoch.
    pub boot_epoch: u64,
    /// The scout it tasks, if any.
    pub scout: Option<VehicleId>,
    /// The operating area's vertices.
    pub area: Option<Vec<Point2>>,
    /// The map's content before the start.
    pub prior: MapPrior,
}

impl FlowSetup {
    /// The flow this setup describes.
    pub fn build(&self) -> Result<UgvFlow, AreaError> {
        let area = self.area.clone().map(Area::new).transpose()?;
        let mut flow = UgvFlow::new(&self.cores, self.me, self.boot_epoch, self.scout, area);
        let map = flow.mapping.mapper_mut().map_mut();
        // As the mission does: a polygon the map refuses is left out the same way each time.
        for ring in &self.prior.free {
            let _ = map.add_free_polygon(ring, Source::Aerial);
        }
        for ring in &self.prior.obstacles {
            let _ = map.add_obstacle_polygon(ring, Source::Aerial);
        }
        Ok(flow)
    }
}

/// The UGV's flow with an optional tap; it dereferences to the flow.
pub struct TappedFlow {
    flow: UgvFlow,
    tap: Option<Box<dyn FlowTap>>,
    outputs: Vec<UgvOutput>,
    /// Outputs of the last handled delivery not yet routed: the executor routes a node's
    /// outputs right after it handles a delivery, so any other routed output is a source's.
    unrouted: usize,
    /// The executor's time, as the mission last told it ([`TappedFlow::at`]).
    now_us: u64,
    /// The tap's keyframe interval, and when the next keyframe is due.
    keyframes: Option<(u64, u64)>,
}

impl std::fmt::Debug for TappedFlow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TappedFlow").field("flow", &self.flow).field("tapped", &self.tap.is_some()).finish()
    }
}

impl TappedFlow {
    /// `flow`, shown to `tap` when there is one.
    pub fn new(flow: UgvFlow, tap: Option<Box<dyn FlowTap>>) -> Self {
        // The setup is the state at 0: the first keyframe is one interval in.
        let keyframes = tap.as_ref().and_then(|t| t.keyframe_every_us()).filter(|&e| e > 0).map(|e| (e, e));
        Self { flow, tap, outputs: Vec::new(), unrouted: 0, now_us: 0, keyframes }
    }

    /// The executor's time is now `now_us` (the time source outputs are shown at).
    pub fn at(&mut self, now_us: u64) {
        self.now_us = now_us;
    }

    /// The tap, to finish it.
    pub fn take_tap(&mut self) -> Option<Box<dyn FlowTap>> {
        self.tap.take()
    }
}

impl std::ops::Deref for TappedFlow {
    type Target = UgvFlow;
    fn deref(&self) -> &UgvFlow {
        &self.flow
    }
}

impl std::ops::DerefMut for TappedFlow {
    fn deref_mut(&mut self) -> &mut UgvFlow {
        &mut self.flow
    }
}

impl Flow for TappedFlow {
    type Delivery = Delivery;
    type Output = UgvOutput;

    fn node_count(&self) -> usize {
        self.flow.node_count()
    }

    fn node_of(&self, d: &Delivery) -> usize {
        self.flow.node_of(d)
    }

    fn route(&mut self, out: UgvOutput, deliver: &mut dyn FnMut(Edge, Delivery)) {
        if let Some(tap) = &mut self.tap {
            if self.unrouted == 0 {
                tap.source(self.now_us, &out);
            } else {
                self.unrouted -= 1;
            }
        }
        self.flow.route(out, deliver);
    }

    fn handle(&mut self, now_us: u64, d: Delivery, emit: &mut dyn FnMut(UgvOutput)) {
        let Some(tap) = &mut self.tap else {
            self.flow.handle(now_us, d, emit);
            return;
        };
        if let Some((every, next)) = &mut self.keyframes {
            if now_us >= *next {
                tap.keyframe(now_us, &self.flow);
                // Past every due time this delivery stands after (a quiet stretch gets one).
                *next = (now_us / *every + 1).saturating_mul(*every);
            }
        }
        let input = d.clone();
        let outputs = &mut self.outputs;
        self.flow.handle(now_us, d, &mut |o| outputs.push(o));
        tap.step(now_us, UgvNode::of(&input), &input, outputs);
        self.unrouted = outputs.len();
        for o in outputs.drain(..) {
            emit(o);
        }
    }
}
