//! The SE(2) A* search, with every buffer owned and reused across plans.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry, GridView};
use glide_messages::local::{Plan, PlanStatus};
use glide_params::UgvParams;

use crate::lattice::{spine_clear, Escape, GoalRegion, Lattice, LatticePose, Successor};
use crate::state_index::StateIndex;
use crate::{proxy_goal, FieldBound, GoalKind, Heuristic, HeuristicKind, LazyField, PlannerConfig};

const NONE: u32 = u32::MAX;

/// Cell sizes the planner accepts, metres; another grid is `NoPath`.
pub(crate) const RESOLUTION_RANGE_M: std::ops::RangeInclusive<f64> = 0.01..=100.0;

/// What one search did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SearchStats {
    /// Nodes taken off the open list and expanded.
    pub expansions: u32,
    /// Successor nodes created or improved.
    pub generated: u32,
    /// The search failed because the goal is not joined to the start at all on this
    /// window: no drivable cell near it, or the combined heuristic's 2D distance field
    /// does not reach the start. No other heading, no back-off and no longer search can
    /// find a path on this map (a search that merely ran out of motions leaves it false).
    pub disconnected: bool,
}

/// The outcome of [`Planner::plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchResult {
    /// True when a path was found (the poses were written).
    pub found: bool,
    /// The goal searched for (moved out of an obstacle if it was inside one).
    pub goal: Point2,
    /// Travel time of the path found, seconds (0 when none).
    pub cost_s: f64,
    /// Effort.
    pub stats: SearchStats,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    x: f64,
    y: f64,
    g: f64,
    parent: u32,
    bin: u16,
    primitive: u16,
    samples_used: u16,
    closed: bool,
    goal: bool,
    /// Its open-list key: an entry with another key is stale.
    key: u64,
    /// The key's heuristic is a lower bound (its field cell is not settled yet).
    bound: bool,
}

impl Node {
    fn pose(&self) -> LatticePose {
        LatticePose { x: self.x, y: self.y, bin: self.bin }
    }
}

/// The planner: the lattice, the distance field and the search buffers (the nodes, the
/// open list and the state → node index, allocated on the first plan and reused).
#[derive(Debug, Clone)]
pub struct Planner {
    config: PlannerConfig,
    ugv: UgvParams,
    lattice: Lattice,
    field: LazyField,
    field_key: Option<(GridGeometry, (u32, u32))>,
    index: StateIndex,
    nodes: Vec<Node>,
    open: BinaryHeap<Reverse<(u64, u32)>>,
    chain: Vec<u32>,
}

impl Planner {
    /// A planner for `config` and the vehicle's limits; primitives are built for 0.5 m cells
    /// and rebuilt when a grid of another resolution arrives.
    pub fn new(config: PlannerConfig, ugv: &UgvParams) -> Self {
        let lattice = Lattice::new(&config, ugv, 0.5);
        Self {
            config,
            ugv: ugv.clone(),
            lattice,
            field: LazyField::new(),
            field_key: None,
            index: StateIndex::default(),
            nodes: Vec::new(),
            open: BinaryHeap::new(),
            chain: Vec::new(),
        }
    }

    /// The config in use.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The lattice in use.
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The distance field of the last combined-heuristic search, grown as far as that
    /// search asked.
    pub fn field(&self) -> &LazyField {
        &self.field
    }

    /// Plan toward a victim on the planning window: the victim itself when inside, else its
    /// proxy goal on the boundary ([`proxy_goal`]). "No path" is a plan with
    /// [`PlanStatus::NoPath`] and no poses.
    pub fn plan_to_victim(
        &mut self,
        view: &GridView<'_>,
        start: Pose2,
        victim: Point2,
        seq: u64,
        stamp_us: u64,
    ) -> (Plan, SearchStats) {
        let mut plan =
            Plan { seq, stamp_us, target: victim, goal: victim, status: PlanStatus::NoPath, poses: Vec::new() };
        let Some(goal) = proxy_goal(view, start.position(), victim) else {
            return (plan, SearchStats::default());
        };
        let r = self.plan(view, start, goal.point, &mut plan.poses);
        plan.goal = r.goal;
        plan.status = match (r.found, goal.kind) {
            (false, _) => PlanStatus::NoPath,
            (true, GoalKind::Victim) => PlanStatus::ReachesGoal,
            (true, GoalKind::Proxy) => PlanStatus::ReachesProxyGoal,
        };
        (plan, r.stats)
    }

    /// A* from `start` to within the goal tolerance of `goal`, both on `view`. On success
    /// `out` holds the poses from the start (its heading snapped to the nearest bin) to the
    /// goal about one cell apart; otherwise it is left empty.
    pub fn plan(&mut self, view: &GridView<'_>, start: Pose2, goal: Point2, out: &mut Vec<Pose2>) -> SearchResult {
        self.search(view, start, goal, out, false)
    }

    /// Like [`Planner::plan`], but reuses the distance field of the previous search when it
    /// was grown over the same window geometry from the same goal cell: for a replan where
    /// only the vehicle moved (it left the path) and the map did not change. The caller
    /// vouches for the map being unchanged; the field then costs nothing.
    pub fn plan_on_unchanged_map(
        &mut self,
        view: &GridView<'_>,
        start: Pose2,
        goal: Point2,
        out: &mut Vec<Pose2>,
    ) -> SearchResult {
        self.search(view, start, goal, out, true)
    }

    fn search(
        &mut self,
        view: &GridView<'_>,
        start: Pose2,
        goal: Point2,
        out: &mut Vec<Pose2>,
        reuse_field: bool,
    ) -> SearchResult {
        out.clear();
        let mut result = SearchResult { found: false, goal, cost_s: 0.0, stats: SearchStats::default() };
        let g = view.geometry;
        if !(start.is_finite() && goal.is_finite()) || view.cells.len() != g.len() || g.is_empty() {
            return result;
        }
        // Primitives are sampled at half a cell: a grid far outside what mapping makes
        // (its resolution_m is validated to 0.05 ..= 10 m) would build a giant lattice.
        if !(RESOLUTION_RANGE_M.contains(&g.resolution_m) && g.origin.is_finite()) {
            return result;
        }
        if (self.lattice.resolution_m() - g.resolution_m).abs() > 1e-9 {
            self.lattice = Lattice::new(&self.config, &self.ugv, g.resolution_m);
        }
        let Some(start_cell) = g.cell_of(start.position()) else {
            return result;
        };
        let asked = goal;
        let Some(goal) = self.relocate_goal(view, goal) else {
            result.stats.disconnected = true;
            return result;
        };
        result.goal = goal;
        let goal_cell = g.cell_of(goal).unwrap_or((0, 0));
        let escape = (view.state(start_cell.0, start_cell.1) == CellState::Occupied)
            .then_some(Escape { centre: start.position(), radius_m: self.config.start_escape_radius_m });
        let combined = self.config.heuristic == HeuristicKind::Combined;
        if combined {
            let key = (g, goal_cell);
            if !(reuse_field && self.field_key == Some(key)) {
                self.field.reset(view, goal_cell, start_cell, self.config.field_downsample);
                self.field_key = Some(key);
            }
            // Grows the field from the goal to the start: the band the search will ask about.
            if escape.is_none() && self.field.metres(view, start_cell.0, start_cell.1).is_none() {
                result.stats.disconnected = true;
                return result;
            }
        }
        // A goal moved out of an obstacle's margin is the closest drivable point to the
        // victim: end in its cell (within half its diagonal), not anywhere within the
        // tolerance (the first pose in reach would be on the near side, farther away).
        let tol = if goal == asked {
            self.config.goal_tolerance_m
        } else {
            self.config.goal_tolerance_m.min(g.resolution_m * std::f64::consts::FRAC_1_SQRT_2)
        };
        // The planner reads its lazily grown field itself (`Heuristic::with_field`).
        let h = Heuristic::new(self.config.lambda, self.ugv.max_speed_mps, goal, tol);
        let region = GoalRegion { point: goal, tolerance_m: tol, spine_m: self.spine_m() };
        let bins = self.lattice.bins() as usize;
        self.index.reset(g.len(), bins);
        self.nodes.clear();
        self.open.clear();

        let bin0 = self.lattice.bin_of(start.heading_rad);
        let start_node = Node {
            x: start.x,
            y: start.y,
            g: 0.0,
            parent: NONE,
            bin: bin0,
            primitive: 0,
            samples_used: 0,
            closed: false,
            goal: start.position().distance(goal) <= tol,
            key: entry(0.0, 0.0),
            bound: false,
        };
        self.index.insert(g.index(start_cell.0, start_cell.1), bin0 as usize, 0);
        self.nodes.push(start_node);
        self.open.push(Reverse((entry(0.0, 0.0), 0)));
        let inv = 1.0 / g.resolution_m;
        let (width, height) = (f64::from(g.width), f64::from(g.height));
        // No sample of a primitive lies farther from its start than its length: a node
        // farther than this from the goal cannot reach it part-way along any primitive.
        let reach = self.lattice.max_length_m() + tol + 1e-6;
        let Self { lattice, field, index, nodes, open, config, .. } = self;
        let max_expansions = config.max_expansions;
        let speed = self.ugv.max_speed_mps.max(1e-3);
        // The cell holding (x, y); `None` off the grid.
        let cell_of = |x: f64, y: f64| {
            let (fx, fy) = ((x - g.origin.x) * inv, (y - g.origin.y) * inv);
            (fx >= 0.0 && fy >= 0.0 && fx < width && fy < height).then(|| fy as usize * g.width as usize + fx as usize)
        };

        while let Some(Reverse((key, n))) = open.pop() {
            let node = nodes[n as usize];
            if node.closed || key != node.key {
                continue;
            }
            if node.bound {
                // Its field distance is only bounded: grow the field until the key is exact
                // or no longer comes first, and queue it again. Nodes are expanded in the
                // order exact keys give; only the field cells that order needs are settled.
                let next = open.peek().map(|Reverse((k, _))| *k);
                // The field term (m − tolerance) / v reaches the next key's f at this m.
                let need_m = next.map_or(f64::INFINITY, |k| (key_f(k) - node.g).max(0.0) * speed + tol);
                let heading = lattice.heading_of(node.bin);
                let p = Point2::new(node.x, node.y);
                let mut bounded = field.tighten_at(view, p, need_m);
                let mut k = keyed(&h, node, heading, bounded);
                if matches!(bounded, FieldBound::AtLeast(_)) && k.is_some_and(|k| next.is_some_and(|nk| k <= nk)) {
                    bounded = field.tighten_at(view, p, f64::INFINITY);
                    k = keyed(&h, node, heading, bounded);
                }
                let Some(k) = k else {
                    // Unreachable per the field: pruned, as the exact heuristic prunes it.
                    nodes[n as usize].closed = true;
                    continue;
                };
                let slot = &mut nodes[n as usize];
                slot.key = k;
                slot.bound = matches!(bounded, FieldBound::AtLeast(_));
                open.push(Reverse((k, n)));
                continue;
            }
            nodes[n as usize].closed = true;
            if node.goal {
                result.found = true;
                result.cost_s = node.g;
                self.reconstruct(n, out);
                return result;
            }
            if result.stats.expansions >= max_expansions {
                break;
            }
            result.stats.expansions += 1;
            let far = (node.x - goal.x).powi(2) + (node.y - goal.y).powi(2) > reach * reach;
            for (p, prim) in lattice.primitives(node.bin).iter().enumerate() {
                let p = p as u16;
                if far {
                    // The successor is the primitive's end: settle the cheap questions (off
                    // the grid, closed, no improvement) before its collision check.
                    let Some(last) = prim.samples.last() else { continue };
                    let Some(cell) = cell_of(node.x + last.dx, node.y + last.dy) else { continue };
                    if let Some(id) = index.get(cell, prim.end_bin as usize) {
                        let old = &nodes[id as usize];
                        if old.closed || node.g + prim.cost_s >= old.g {
                            continue;
                        }
                    }
                }
                let Some(s): Option<Successor> = lattice.try_primitive(view, node.pose(), p, &region, escape) else {
                    continue;
                };
                let g_new = node.g + s.cost_s;
                let fresh = Node {
                    x: s.x,
                    y: s.y,
                    g: g_new,
                    parent: n,
                    bin: s.bin,
                    primitive: p,
                    samples_used: s.samples_used,
                    closed: false,
                    goal: s.reaches_goal,
                    key: entry(g_new, g_new),
                    bound: false,
                };
                if s.reaches_goal {
                    // Goal nodes are not merged by state: the cheapest one pops first.
                    let id = nodes.len() as u32;
                    nodes.push(fresh);
                    open.push(Reverse((fresh.key, id)));
                    result.stats.generated += 1;
                    continue;
                }
                // In the grid: the primitive's samples all were.
                let Some(cell) = cell_of(s.x, s.y) else { continue };
                let existing = index.get(cell, s.bin as usize);
                // Settle the cheap questions (closed, not an improvement) before the heuristic.
                if let Some(id) = existing {
                    let old = &nodes[id as usize];
                    if old.closed || g_new >= old.g {
                        continue;
                    }
                }
                let heading = lattice.heading_of(s.bin);
                let mut bound = false;
                let est = if !combined {
                    Some(h.paper(s.x, s.y, heading))
                } else if escape.is_some() {
                    h.with_field(s.x, s.y, heading, field.metres_at(view, Point2::new(s.x, s.y)))
                } else {
                    // What the field knows without growing; a bound is made exact on pop.
                    match field.bound_at(view, Point2::new(s.x, s.y)) {
                        FieldBound::Exact(m) => h.with_field(s.x, s.y, heading, m),
                        FieldBound::AtLeast(m) => {
                            bound = true;
                            h.with_field(s.x, s.y, heading, Some(m))
                        }
                    }
                };
                let est = match est {
                    Some(v) => v,
                    // Unreachable per the field; inside the escape zone the field is blind.
                    None if escape.is_some_and(|e| (s.x - e.centre.x).hypot(s.y - e.centre.y) <= e.radius_m) => {
                        h.paper(s.x, s.y, heading)
                    }
                    None => continue,
                };
                let fresh = Node { key: entry(g_new + est, g_new), bound, ..fresh };
                let id = match existing {
                    Some(id) => {
                        // The cheaper arrival's pose replaces the old one, so the path stays
                        // continuous (the parent's primitive ends exactly here).
                        nodes[id as usize] = fresh;
                        id
                    }
                    None => {
                        let id = nodes.len() as u32;
                        index.insert(cell, s.bin as usize, id);
                        nodes.push(fresh);
                        id
                    }
                };
                result.stats.generated += 1;
                open.push(Reverse((fresh.key, id)));
            }
        }
        result
    }

    /// The goal itself, or when its cell is occupied the nearest non-occupied cell centre
    /// within the goal search radius; `None` when the goal is off the grid or boxed in.
    /// Half the length less half the width: how far the body reaches beyond the window's
    /// dilation ahead and behind its centre, metres.
    fn spine_m(&self) -> f64 {
        (self.ugv.length_m - self.ugv.width_m).max(0.0) / 2.0
    }

    /// Whether the body fits with its centre at `c` at some of the lattice's headings.
    fn fits(&self, view: &GridView<'_>, c: Point2) -> bool {
        let bins = self.lattice.bins();
        (0..bins).any(|b| {
            let h = f64::from(b) * std::f64::consts::TAU / f64::from(bins);
            spine_clear(view, c.x, c.y, h, self.spine_m())
        })
    }

    /// The point the planner plans to for `goal` on `view`: the goal itself, or the closest
    /// non-occupied cell centre within `goal_search_radius_m` where the body fits at some
    /// heading, when the goal lies in an occupied cell (`None` when there is none, or the
    /// goal is off the window). Beside an obstacle is often closer than head-on.
    pub fn relocate_goal(&self, view: &GridView<'_>, goal: Point2) -> Option<Point2> {
        let g = view.geometry;
        let (gx, gy) = g.cell_of(goal)?;
        if view.state(gx, gy) != CellState::Occupied {
            return Some(goal);
        }
        let r = (self.config.goal_search_radius_m / g.resolution_m).ceil() as i64;
        let mut best: Option<(Point2, f64)> = None;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (i64::from(gx) + dx, i64::from(gy) + dy);
                if x < 0 || y < 0 || x >= i64::from(g.width) || y >= i64::from(g.height) {
                    continue;
                }
                if view.state(x as u32, y as u32) == CellState::Occupied {
                    continue;
                }
                let c = g.center_of(x as u32, y as u32);
                let d = c.distance(goal);
                if d <= self.config.goal_search_radius_m && best.is_none_or(|(_, bd)| d < bd) && self.fits(view, c) {
                    best = Some((c, d));
                }
            }
        }
        best.map(|(c, _)| c)
    }

    fn reconstruct(&mut self, last: u32, out: &mut Vec<Pose2>) {
        self.chain.clear();
        let mut n = last;
        while n != NONE {
            self.chain.push(n);
            n = self.nodes[n as usize].parent;
        }
        let first = self.nodes[*self.chain.last().unwrap_or(&0) as usize];
        out.push(Pose2::new(first.x, first.y, self.lattice.heading_of(first.bin)));
        for w in self.chain.iter().rev().collect::<Vec<_>>().windows(2) {
            let (a, b) = (self.nodes[*w[0] as usize], self.nodes[*w[1] as usize]);
            self.lattice.append_poses(a.pose(), b.primitive, b.samples_used, out);
        }
    }
}

/// The open-list key of `node` at `heading` given what the field knows of its cell; `None`
/// when the field says the goal cannot be reached from it.
fn keyed(h: &Heuristic, node: Node, heading: f64, bounded: FieldBound) -> Option<u64> {
    let m = match bounded {
        FieldBound::Exact(m) => m,
        FieldBound::AtLeast(m) => Some(m),
    };
    h.with_field(node.x, node.y, heading, m).map(|est| entry(node.g + est, node.g))
}

/// The `f` of an open-list key.
fn key_f(key: u64) -> f64 {
    f64::from(f32::from_bits((key >> 32) as u32))
}

/// An open-list key: `f` (non-negative, so its bits order like the value), ties broken
/// toward the larger `g` (the node deeper along its path, as `pathfinding` and most A*
/// implementations do: it reaches the goal without widening the front of equal-f nodes).
fn entry(f: f64, g: f64) -> u64 {
    (u64::from((f as f32).max(0.0).to_bits()) << 32) | u64::from(!(g as f32).max(0.0).to_bits())
}
