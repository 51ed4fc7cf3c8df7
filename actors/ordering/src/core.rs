//! The ordering state: the current order, the grid paths of its legs, and when to
//! recompute it.
//!
//! Computing the matrix costs one Dijkstra field per victim over the whole planning window
//! (tens of milliseconds at 8–12 victims), and the window changes about ten times a second,
//! so the order is recomputed only when an input can change it:
//!
//! * the victim set changed (added, removed, or moved by more than `victim_moved_m`): at
//!   once;
//! * a map change brought new obstacles and one of them lies within one cell
//!   (8-neighbourhood) of a leg of the current order: at most once every `min_recompute_s`;
//!   a triggering change inside that interval stays pending until it has passed;
//! * some victim is unreachable and the map changed (a change may open a way to it), at the
//!   same rate.
//!
//! With no victim or one there is nothing to order and no matrix is computed: the order is
//! that victim, and whether it can be reached is the planner's business (it plans on the
//! same window and reports `NoPath`).

use std::collections::BTreeMap;

use glide_messages::grid::{CellState, GridView};
use glide_messages::local::MapChange;
use glide_messages::Point2;
use glide_params::UgvParams;

use crate::config::OrderingConfig;
use crate::matrix::{MatrixBuilder, TimeMatrix};
use crate::solve::{arrivals, sequence_cost, Method, OrderSolver, VisitOrder};

/// Why the order is (re)computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecomputeReason {
    /// No order yet.
    First,
    /// Victims were added, removed (reached) or moved by more than `victim_moved_m`.
    VictimsChanged,
    /// A map change put a new obstacle within one cell of a leg of the current order (or
    /// changed the map while some victim is unreachable), and `min_recompute_s` has passed
    /// since the last such recompute: the matrix is recomputed and the order replaced only
    /// if [`matrix_alters_order`] says so and the new order is better.
    MapChanged,
}

/// True when the victim–victim part of the matrix or any victim's reachability differs by
/// more than `tolerance_s`. The vehicle row is not compared on values: it changes
/// whenever the vehicle moves, which does not by itself call for a new order.
pub fn matrix_alters_order(old: &TimeMatrix, new: &TimeMatrix, tolerance_s: f64) -> bool {
    if old.len() != new.len() {
        return true;
    }
    let n = old.len();
    if (0..n).any(|i| old.reachable(i) != new.reachable(i)) {
        return true;
    }
    (0..n).any(|i| {
        (0..n).any(|j| {
            let (a, b) = (old.between(i, j), new.between(i, j));
            a.is_finite() != b.is_finite() || (a.is_finite() && (a - b).abs() > tolerance_s)
        })
    })
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Current {
    victims: Vec<Point2>,
    /// `None` when there was nothing to order (no victim or one).
    matrix: Option<TimeMatrix>,
    order: VisitOrder,
}

/// The world cells within one cell (Chebyshev) of the current legs, each with whether it
/// read occupied when last looked at, so that a map change is judged by the cells it newly
/// occupies: a leg that runs along a wall has occupied cells beside it from the start.
///
/// Cells are keyed in a world-fixed lattice of the window's resolution anchored at the ENU
/// origin (where the mapper aligns its windows), so they stay put when the window
/// recentres; a key is looked up in a window through its centre. A sorted map, so that a
/// keyframe of it serialises the same way each time (what is computed from it does not
/// depend on the order).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Corridor {
    resolution_m: f64,
    cells: BTreeMap<(i64, i64), bool>,
}

impl Corridor {
    /// The lattice cell holding `p`.
    fn key(resolution_m: f64, p: Point2) -> (i64, i64) {
        ((p.x / resolution_m).floor() as i64, (p.y / resolution_m).floor() as i64)
    }

    /// The centre of lattice cell `key`.
    fn centre(resolution_m: f64, (kx, ky): (i64, i64)) -> Point2 {
        Point2::new((kx as f64 + 0.5) * resolution_m, (ky as f64 + 0.5) * resolution_m)
    }

    fn clear(&mut self) {
        self.cells.clear();
    }

    /// The cells around `legs`, with their occupancy in `grid` (outside it: not occupied).
    fn rebuild(&mut self, legs: &[Vec<Point2>], grid: &GridView<'_>) {
        self.cells.clear();
        self.resolution_m = grid.geometry.resolution_m;
        if !(self.resolution_m.is_finite() && self.resolution_m > 0.0) {
            return;
        }
        for leg in legs {
            for w in leg.windows(2) {
                // Samples at most a cell apart along both axes: their cells form an
                // 8-connected line (cell centres a step apart give just the two ends).
                let (a, b) = (w[0], w[1]);
                let span = (b.x - a.x).abs().max((b.y - a.y).abs()) / self.resolution_m;
                let steps = span.ceil().clamp(1.0, 1e6) as usize;
                for k in 0..=steps {
                    let t = k as f64 / steps as f64;
                    let (kx, ky) =
                        Self::key(self.resolution_m, Point2::new(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t));
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            self.cells.insert((kx + dx, ky + dy), false);
                        }
                    }
                }
            }
        }
        let g = grid.geometry;
        let res = self.resolution_m;
        for (key, occupied) in &mut self.cells {
            *occupied =
                g.cell_of(Self::centre(res, *key)).is_some_and(|(x, y)| grid.state(x, y) == CellState::Occupied);
        }
    }

    /// Bring the cells inside `change.changed` up to date with `grid`. True when the change
    /// brought new obstacles and one of them is a corridor cell that was not occupied.
    fn observe(&mut self, grid: &GridView<'_>, change: &MapChange) -> bool {
        let g = grid.geometry;
        let mut hit = false;
        let res = self.resolution_m;
        for (key, occupied) in &mut self.cells {
            let Some((x, y)) = g.cell_of(Self::centre(res, *key)) else { continue };
            if !change.changed.contains(x, y) {
                continue;
            }
            let now = grid.state(x, y) == CellState::Occupied;
            hit |= change.new_obstacles && now && !*occupied;
            *occupied = now;
        }
        hit
    }
}

/// Keeps the visiting order of the victims still to reach, and the grid path of each of
/// its legs.
///
/// Call [`Ordering::update`] with every new map (and the change it brings), and whenever
/// the victim list may have changed; it recomputes only when
/// [`Ordering::recompute_reason`] says so. Victim indices in the order refer to the slice
/// last given to `update`; the caller removes a victim from that list once the tracking
/// controller reports arrival. Time is the caller's monotonic clock: the core never reads
/// one.
#[derive(Debug, Clone)]
pub struct Ordering {
    config: OrderingConfig,
    speed_mps: f64,
    builder: MatrixBuilder,
    solver: OrderSolver,
    current: Option<Current>,
    legs: Vec<Vec<Point2>>,
    corridor: Corridor,
    map_pending: bool,
    last_map_recompute_us: Option<u64>,
    recomputations: u64,
}

/// What an [`Ordering`] knows between updates: the current order and its matrix, the legs
/// and their corridor, the pending map trigger and the counters. The matrix builder and the
/// solver only keep buffers each computation overwrites, so they are left out.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct OrderingCoreState {
    current: Option<Current>,
    legs: Vec<Vec<Point2>>,
    corridor: Corridor,
    map_pending: bool,
    last_map_recompute_us: Option<u64>,
    recomputations: u64,
}

impl Ordering {
    /// An ordering with no order yet; travel times are costed at `ugv.max_speed_mps`.
    pub fn new(config: OrderingConfig, ugv: &UgvParams) -> Self {
        Self {
            config,
            speed_mps: ugv.max_speed_mps,
            builder: MatrixBuilder::new(),
            solver: OrderSolver::new(),
            current: None,
            legs: Vec::new(),
            corridor: Corridor::default(),
            map_pending: false,
            last_map_recompute_us: None,
            recomputations: 0,
        }
    }

    /// What the ordering knows so far (see [`OrderingCoreState`]).
    pub fn snapshot(&self) -> OrderingCoreState {
        OrderingCoreState {
            current: self.current.clone(),
            legs: self.legs.clone(),
            corridor: self.corridor.clone(),
            map_pending: self.map_pending,
            last_map_recompute_us: self.last_map_recompute_us,
            recomputations: self.recomputations,
        }
    }

    /// Take up `state` in place of what the ordering knows; its config stays its own.
    pub fn restore(&mut self, state: OrderingCoreState) {
        self.current = state.current;
        self.legs = state.legs;
        self.corridor = state.corridor;
        self.map_pending = state.map_pending;
        self.last_map_recompute_us = state.last_map_recompute_us;
        self.recomputations = state.recomputations;
    }

    /// Whether `update` with these victims at `now_us` would recompute, and why (map
    /// changes already given to `update` count; a new one is judged when it is given).
    pub fn recompute_reason(&self, victims: &[Point2], now_us: u64) -> Option<RecomputeReason> {
        let Some(c) = &self.current else { return Some(RecomputeReason::First) };
        let moved = c.victims.len() != victims.len()
            || c.victims.iter().zip(victims).any(|(a, b)| {
                let d = a.distance(*b);
                d.is_nan() || d > self.config.victim_moved_m
            });
        if moved {
            Some(RecomputeReason::VictimsChanged)
        } else if self.map_pending && self.interval_passed(now_us) {
            Some(RecomputeReason::MapChanged)
        } else {
            None
        }
    }

    fn interval_passed(&self, now_us: u64) -> bool {
        let interval_us = (self.config.min_recompute_s.max(0.0) * 1e6) as u64;
        self.last_map_recompute_us.is_none_or(|t| now_us.saturating_sub(t) >= interval_us)
    }

    /// Bring the order up to date. `grid` is the latest planning window and `change` the
    /// change it brought since the previous call (`None` when the map did not change);
    /// `now_us` is the caller's monotonic time, microseconds. Returns the order when it
    /// changed (a new order the planner must plan to), `None` when nothing changed.
    pub fn update(
        &mut self,
        grid: &GridView<'_>,
        change: Option<&MapChange>,
        vehicle: Point2,
        victims: &[Point2],
        now_us: u64,
    ) -> Option<&VisitOrder> {
        if let Some(change) = change {
            self.observe(grid, change);
        }
        let reason = self.recompute_reason(victims, now_us)?;
        // A recompute of any kind uses the latest grid, so it serves a pending map trigger too.
        self.map_pending = false;
        let cfg = &self.config;
        if reason != RecomputeReason::MapChanged {
            let (matrix, order) = if victims.len() <= 1 {
                (None, trivial_order(vehicle, victims, self.speed_mps, cfg))
            } else {
                let matrix = self.builder.compute(grid, vehicle, victims, self.speed_mps);
                self.recomputations += 1;
                let order =
                    self.solver.solve(&matrix, cfg.objective, cfg.exact_max_victims, cfg.max_local_search_passes);
                (Some(matrix), order)
            };
            self.current = Some(Current { victims: victims.to_vec(), matrix, order });
            self.rebuild_legs(grid, victims);
            return self.current.as_ref().map(|c| &c.order);
        }
        self.last_map_recompute_us = Some(now_us);
        let matrix = self.builder.compute(grid, vehicle, victims, self.speed_mps);
        self.recomputations += 1;
        let c = self.current.as_mut().expect("MapChanged implies a current order");
        let changed = match c.matrix.as_ref() {
            Some(old) if !matrix_alters_order(old, &matrix, cfg.matrix_tolerance_s) => false,
            _ => {
                let candidate =
                    self.solver.solve(&matrix, cfg.objective, cfg.exact_max_victims, cfg.max_local_search_passes);
                let same_reach = candidate.unreachable == c.order.unreachable;
                let kept_cost = sequence_cost(&matrix, &c.order.sequence, cfg.objective);
                if same_reach && candidate.cost_s >= kept_cost - cfg.matrix_tolerance_s {
                    // Keep the order, with times refreshed on the new matrix.
                    c.order.arrival_s = arrivals(&matrix, &c.order.sequence);
                    c.order.cost_s = kept_cost;
                    false
                } else {
                    let same_sequence = same_reach && candidate.sequence == c.order.sequence;
                    c.order = candidate;
                    !same_sequence
                }
            }
        };
        c.matrix = Some(matrix);
        self.rebuild_legs(grid, victims);
        if changed {
            self.current.as_ref().map(|c| &c.order)
        } else {
            None
        }
    }

    /// Judge a map change against the current legs: a new obstacle beside one (or any
    /// change while a victim is unreachable) makes a map recompute pending.
    fn observe(&mut self, grid: &GridView<'_>, change: &MapChange) {
        let Some(c) = &self.current else { return };
        if change.changed.is_empty() {
            return;
        }
        let beside_leg = self.corridor.observe(grid, change);
        if beside_leg || !c.order.unreachable.is_empty() {
            self.map_pending = true;
        }
    }

    /// The legs of the current order from the builder's last fields, and the corridor
    /// around them.
    fn rebuild_legs(&mut self, grid: &GridView<'_>, victims: &[Point2]) {
        self.legs.clear();
        let Some(c) = &self.current else {
            self.corridor.clear();
            return;
        };
        if c.matrix.is_some() {
            let mut from = None;
            for &to in &c.order.sequence {
                let mut path = Vec::new();
                // Every leg between reachable victims has a path (see `leg_path`); an empty
                // one would only mean a grid that does not match the fields.
                self.builder.leg_path(grid, victims, from, to, &mut path);
                self.legs.push(path);
                from = Some(to);
            }
        }
        self.corridor.rebuild(&self.legs, grid);
    }

    /// The current order, if any.
    pub fn order(&self) -> Option<&VisitOrder> {
        self.current.as_ref().map(|c| &c.order)
    }

    /// The matrix the current order was computed on (`None` with no order, or when there
    /// was nothing to order: no victim or one).
    pub fn matrix(&self) -> Option<&TimeMatrix> {
        self.current.as_ref().and_then(|c| c.matrix.as_ref())
    }

    /// The grid path of each leg of the current order, ENU: leg `k` runs to victim
    /// `sequence[k]`, from the vehicle's position at the last recompute for `k = 0` and
    /// from victim `sequence[k - 1]` otherwise (each path starts at its source and ends at
    /// its victim, through the centres of the cells between). Empty when no matrix was
    /// computed (no victim or one).
    pub fn legs(&self) -> &[Vec<Point2>] {
        &self.legs
    }

    /// Matrix computations so far (each is one Dijkstra field from the vehicle and one per
    /// victim).
    pub fn recomputations(&self) -> u64 {
        self.recomputations
    }

    /// True when a map change has called for a recompute that waits for `min_recompute_s`
    /// to pass: the caller should call `update` again (with no change) once it has.
    pub fn map_recompute_pending(&self) -> bool {
        self.map_pending
    }

    /// The victims the current order indexes into.
    pub fn victims(&self) -> &[Point2] {
        self.current.as_ref().map_or(&[], |c| &c.victims)
    }

    /// The settings.
    pub fn config(&self) -> &OrderingConfig {
        &self.config
    }
}

/// The order of no victim or one, without a matrix: the victim (reachable or not, the
/// planner finds out), with the straight-line time at top speed as its arrival (a lower
/// bound).
fn trivial_order(vehicle: Point2, victims: &[Point2], speed_mps: f64, cfg: &OrderingConfig) -> VisitOrder {
    let arrival_s: Vec<f64> = victims.iter().map(|v| vehicle.distance(*v) / speed_mps).collect();
    VisitOrder {
        sequence: (0..victims.len()).collect(),
        unreachable: Vec::new(),
        cost_s: arrival_s.iter().sum(),
        arrival_s,
        objective: cfg.objective,
        method: Method::Trivial,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::geometry::CellBox;
    use glide_messages::grid::GridGeometry;

    fn geometry() -> GridGeometry {
        GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 1.0, width: 60, height: 30 }
    }

    fn change(seq: u64, changed: CellBox) -> MapChange {
        MapChange { seq, changed, new_obstacles: true }
    }

    #[test]
    fn recomputes_on_new_victims_and_on_new_obstacles_beside_a_leg() {
        let g = geometry();
        let all = CellBox { x0: 0, y0: 0, x1: g.width, y1: g.height };
        let mut cells = vec![0u8; g.len()];
        let mut o = Ordering::new(OrderingConfig::default(), &UgvParams::default());
        let vehicle = Point2::new(30.5, 2.5);
        let victims = vec![Point2::new(10.5, 20.5), Point2::new(50.5, 20.5)];
        let view = GridView::new(g, &cells).unwrap();
        assert_eq!(o.recompute_reason(&victims, 0), Some(RecomputeReason::First));
        let first = o.update(&view, None, vehicle, &victims, 0).expect("first order").clone();
        assert_eq!(first.sequence.len(), 2);
        assert_eq!(o.legs().len(), 2);
        assert_eq!(o.recomputations(), 1);
        assert_eq!(o.recompute_reason(&victims, 0), None);
        assert!(o.update(&view, None, vehicle, &victims, 0).is_none());

        // A new obstacle far from every leg: no matrix.
        cells[g.index(30, 29)] = 2;
        let view = GridView::new(g, &cells).unwrap();
        assert!(o.update(&view, Some(&change(2, all)), vehicle, &victims, 1).is_none());
        assert_eq!(o.recomputations(), 1);
        assert_eq!(o.recompute_reason(&victims, 1), None);

        // Wall off the first victim: the ring touches the end of its leg, the matrix is
        // recomputed and the order reports it unreachable.
        let target = first.sequence[0];
        let (vx, vy) = (victims[target].x as u32, victims[target].y as u32);
        for dx in 0..3 {
            for dy in 0..3 {
                if (dx, dy) != (1, 1) {
                    cells[g.index(vx + dx - 1, vy + dy - 1)] = 2;
                }
            }
        }
        let view = GridView::new(g, &cells).unwrap();
        let ring = CellBox { x0: vx - 1, y0: vy - 1, x1: vx + 2, y1: vy + 2 };
        let changed =
            o.update(&view, Some(&change(3, ring)), vehicle, &victims, 2).expect("reachability changed").clone();
        assert_eq!(o.recomputations(), 2);
        assert_eq!(changed.unreachable, vec![target]);
        assert_eq!(changed.sequence, vec![1 - target]);
        assert_eq!(o.legs().len(), 1);

        // A victim added.
        let mut more = victims.clone();
        more.push(Point2::new(30.5, 10.5));
        assert_eq!(o.recompute_reason(&more, 3), Some(RecomputeReason::VictimsChanged));
        let third = o.update(&view, None, vehicle, &more, 3).expect("victims changed");
        assert_eq!(third.sequence[0], 2, "the new victim lies on the way");
        assert_eq!(o.recomputations(), 3);
    }

    #[test]
    fn matrix_alters_order_ignores_the_vehicle_row() {
        let a = TimeMatrix::new(vec![1.0, 2.0], vec![0.0, 5.0, 5.0, 0.0]).unwrap();
        let moved = TimeMatrix::new(vec![9.0, 0.5], vec![0.0, 5.0, 5.0, 0.0]).unwrap();
        assert!(!matrix_alters_order(&a, &moved, 1.0));
        let detour = TimeMatrix::new(vec![1.0, 2.0], vec![0.0, 7.0, 7.0, 0.0]).unwrap();
        assert!(matrix_alters_order(&a, &detour, 1.0));
        assert!(!matrix_alters_order(&a, &detour, 3.0));
        let cut = TimeMatrix::new(vec![1.0, f64::INFINITY], vec![0.0, 5.0, 5.0, 0.0]).unwrap();
        assert!(matrix_alters_order(&a, &cut, 100.0));
    }
}
