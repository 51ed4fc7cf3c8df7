//! The ordering actor's per-message logic as a pure step function: [`OrderingNode::handle`]
//! takes one input with the time it is handled at, keeps the latest window, pose, victim
//! list and reached victims, brings the order up to date ([`Ordering::update`]) and emits
//! every changed order. The ractor shell ([`crate::actor`]) and the lock-step simulator both
//! drive it, so they run the same logic.
//!
//! No clock, runtime, channel or global is read here: time enters as `now_us`, the
//! vehicle's monotonic microseconds.

use std::sync::Arc;

use glide_messages::grid::{GridGeometry, GridView};
use glide_messages::local::MapChange;
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;

use crate::config::OrderingConfig;
use crate::core::{Ordering, OrderingCoreState};
use crate::solve::VisitOrder;

/// A changed order with the victims it indexes into.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrderUpdate {
    /// The victims still to reach.
    pub victims: Vec<Point2>,
    /// Their order.
    pub order: VisitOrder,
}

impl OrderUpdate {
    /// The victim to drive to now (the planner's target).
    pub fn first_victim(&self) -> Option<Point2> {
        self.order.first().map(|i| self.victims[i])
    }

    /// The victim after it (scout tasking's extension).
    pub fn second_victim(&self) -> Option<Point2> {
        self.order.second().map(|i| self.victims[i])
    }
}

/// What the ordering node (and the actor around it) accepts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum OrderingMsg {
    /// A new planning window.
    Map {
        /// What changed in it (judged against the current order's legs).
        change: MapChange,
        /// Where it lies.
        geometry: GridGeometry,
        /// One byte per cell.
        cells: Arc<[u8]>,
    },
    /// The vehicle's pose.
    Pose(Pose2),
    /// The victims known so far (replaces the list; reached ones are removed here).
    Victims(Vec<Point2>),
    /// Tracking reached this goal: the victim nearest to it (within `max_m`) is done.
    Arrived {
        /// The goal reached.
        goal: Point2,
        /// How far the victim may be from it, metres.
        max_m: f64,
    },
    /// The planner found no way to this victim inside the operating area: it is left out
    /// of every order from then on.
    Unreachable(Point2),
}

/// The ordering node: an [`Ordering`] with the latest inputs it is computed from.
///
/// Each message updates what it carries and then brings the order up to date, except a
/// pose while an order exists and no map recompute is pending (the pose alone never calls
/// for a recompute; it is used at the next one). Nothing is computed before both a window
/// and a pose have arrived. Victims reported reached or unreachable are left out of every
/// order from then on. The same `(now_us, msg)` sequence always gives the same emissions.
#[derive(Debug, Clone)]
pub struct OrderingNode {
    ordering: Ordering,
    map: Option<(GridGeometry, Arc<[u8]>)>,
    /// The latest map's change, until the core has seen it.
    change: Option<MapChange>,
    pose: Option<Pose2>,
    victims: Vec<Point2>,
    reached: Vec<Point2>,
    unreachable: Vec<Point2>,
}

/// What an [`OrderingNode`] knows between inputs: its core's state and the latest inputs.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct OrderingState {
    core: OrderingCoreState,
    map: Option<(GridGeometry, Arc<[u8]>)>,
    change: Option<MapChange>,
    pose: Option<Pose2>,
    victims: Vec<Point2>,
    reached: Vec<Point2>,
    unreachable: Vec<Point2>,
}

impl OrderingNode {
    /// A node with no input yet; travel times are costed at `ugv.max_speed_mps`.
    pub fn new(config: OrderingConfig, ugv: &UgvParams) -> Self {
        Self {
            ordering: Ordering::new(config, ugv),
            map: None,
            change: None,
            pose: None,
            victims: Vec::new(),
            reached: Vec::new(),
            unreachable: Vec::new(),
        }
    }

    /// What the node knows so far (see [`OrderingState`]); its config is the setup's.
    pub fn snapshot(&self) -> OrderingState {
        OrderingState {
            core: self.ordering.snapshot(),
            map: self.map.clone(),
            change: self.change,
            pose: self.pose,
            victims: self.victims.clone(),
            reached: self.reached.clone(),
            unreachable: self.unreachable.clone(),
        }
    }

    /// Take up `state` in place of what the node knows.
    pub fn restore(&mut self, state: OrderingState) {
        self.ordering.restore(state.core);
        self.map = state.map;
        self.change = state.change;
        self.pose = state.pose;
        self.victims = state.victims;
        self.reached = state.reached;
        self.unreachable = state.unreachable;
    }

    /// Handle one input at `now_us` and emit the order through `emit` when it changed (at
    /// most once per call).
    pub fn handle(&mut self, now_us: u64, msg: OrderingMsg, emit: &mut dyn FnMut(OrderUpdate)) {
        match msg {
            OrderingMsg::Map { change, geometry, cells } => {
                self.map = Some((geometry, cells));
                self.change = Some(change);
            }
            // The pose alone never triggers a recompute (see `Ordering::recompute_reason`);
            // it is used at the next recompute. It does give a map recompute that waits for
            // `min_recompute_s` its chance when no new map comes.
            OrderingMsg::Pose(p) => {
                self.pose = Some(p);
                if self.ordering.order().is_some() && !self.ordering.map_recompute_pending() {
                    return;
                }
            }
            OrderingMsg::Victims(v) => self.victims = v,
            OrderingMsg::Arrived { goal, max_m } => {
                let nearest = self
                    .victims
                    .iter()
                    .filter(|v| !self.reached.contains(v))
                    .min_by(|a, b| a.distance(goal).total_cmp(&b.distance(goal)))
                    .copied();
                if let Some(v) = nearest.filter(|v| v.distance(goal) <= max_m) {
                    self.reached.push(v);
                }
            }
            OrderingMsg::Unreachable(target) => {
                let same = self.ordering.config().victim_moved_m.max(1e-6);
                if let Some(v) = self.victims.iter().find(|v| v.distance(target) <= same).copied() {
                    if !self.unreachable.contains(&v) {
                        tracing::warn!(x = v.x, y = v.y, "victim unreachable: left out of the order");
                        self.unreachable.push(v);
                    }
                }
            }
        }
        self.refresh(now_us, emit);
    }

    /// Bring the order up to date with the latest inputs at `now_us`.
    fn refresh(&mut self, now_us: u64, emit: &mut dyn FnMut(OrderUpdate)) {
        let (Some((geometry, cells)), Some(pose)) = (&self.map, self.pose) else { return };
        let Some(view) = GridView::new(*geometry, cells) else { return };
        // A change that came before the first pose waits here (or is replaced by the next
        // one): with no order yet there is no leg it could touch.
        let change = self.change.take();
        // Reached victims stay reached when the mapper refines their positions a little.
        let same = self.ordering.config().victim_moved_m.max(1e-6);
        let done = |v: &Point2| self.reached.iter().chain(&self.unreachable).any(|r| r.distance(*v) <= same);
        let remaining: Vec<Point2> = self.victims.iter().copied().filter(|v| !done(v)).collect();
        let update = self
            .ordering
            .update(&view, change.as_ref(), pose.position(), &remaining, now_us)
            .map(|order| OrderUpdate { victims: remaining, order: order.clone() });
        if let Some(update) = update {
            emit(update);
        }
    }

    /// Matrix computations so far (the core's counter, [`Ordering::recomputations`]).
    pub fn recomputations(&self) -> u64 {
        self.ordering.recomputations()
    }

    /// The ordering core (current order, legs, matrix).
    pub fn ordering(&self) -> &Ordering {
        &self.ordering
    }

    /// The victims reported reached, in the order they were reached.
    pub fn reached(&self) -> &[Point2] {
        &self.reached
    }

    /// The victims given up as unreachable, in the order they were given up.
    pub fn unreachable(&self) -> &[Point2] {
        &self.unreachable
    }
}
