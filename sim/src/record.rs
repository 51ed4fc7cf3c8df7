//! What the lock-step mission shows a recorder, and what replay needs to rebuild its flow.
//!
//! [`TappedFlow`] wraps the UGV's flow for the executor: every delivery a node handles is
//! shown to a [`FlowTap`] with the time, the node and the outputs it emitted (a
//! [`CoreStep`]), and every output a source outside the flow injects (the pose, the LiDAR,
//! the fleet link, the mission's start) is shown as it is routed. [`FlowSetup`] is
//! everything the flow is built from, so that [`crate::replay`] builds the same one.

use glide_mapping::evidence::Source;
use glide_messages::area::AreaError;
use glide_messages::{Area, Point2, VehicleId};
use glide_roles::lockstep::Flow;
use glide_roles::ugv::{Delivery, UgvConfig, UgvFlow, UgvNode, UgvOutput};
use glide_roles::Edge;
use serde::{Deserialize, Serialize};

/// Sees the flow's traffic (see the module docs).
pub trait FlowTap {
    /// `node` handled `input` at `now_us` and emitted `outputs`, in order.
    fn step(&mut self, now_us: u64, node: UgvNode, input: &Delivery, outputs: &[UgvOutput]);
    /// A source outside the flow injected `out` at `now_us`.
    fn source(&mut self, now_us: u64, out: &UgvOutput);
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
}

impl std::fmt::Debug for TappedFlow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TappedFlow").field("flow", &self.flow).field("tapped", &self.tap.is_some()).finish()
    }
}

impl TappedFlow {
    /// `flow`, shown to `tap` when there is one.
    pub fn new(flow: UgvFlow, tap: Option<Box<dyn FlowTap>>) -> Self {
        Self { flow, tap, outputs: Vec::new(), unrouted: 0, now_us: 0 }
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
