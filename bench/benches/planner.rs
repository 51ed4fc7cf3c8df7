//! Full replans on the 300 x 300 planning window: open map, U-trap and line barrier, at 16
//! and 72 heading bins, with the default (combined) heuristic and the paper's alone; beside
//! the `pathfinding` crate's `astar` on the same lattice (states, primitives, collision
//! checks), costs and heuristic values, in the same run.
//!
//! Ours: `Planner::plan` (its distance field grown lazily from the goal toward the start,
//! then the search) and `Planner::plan_on_unchanged_map` (search only, the field kept).
//! `pathfinding`'s `astar` is timed with the combined heuristic's distance field built three
//! ways, each giving the same values (checked at start-up):
//! - `dijkstra_all`: by `pathfinding`'s own `dijkstra_all` over the coarse cells (what a
//!   developer using the crate writes), then copied into a dense array for lookups;
//! - `lazy`: our [`LazyField`], grown as its searches ask (the same field code as ours);
//! - `full`: our [`DistanceField`], the whole window by Dial's algorithm;
//! - and search only, with the full field computed beforehand.
//!
//! Run: `cargo bench -p glide-bench --bench planner`; `GLIDE_BENCH_FILTER="u_trap 16
//! combined"` runs the cases whose "scenario bins heuristic" contains the text,
//! `GLIDE_BENCH_QUICK=1` two runs per timing.

use std::hash::{Hash, Hasher};

use glide_bench::{print_summary, round3, Samples};
use glide_mapping::{Mapper, MappingConfig};
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridView};
use glide_planner::lattice::{GoalRegion, Lattice, LatticePose};
use glide_planner::{
    DistanceField, Heuristic, HeuristicKind, LazyField, Planner, PlannerConfig, DIAGONAL_UNITS, SIDE_UNITS, UNREACHABLE,
};
use glide_runtime::config::UgvParams;
use serde_json::json;

const START: Pose2 = Pose2::new(-60.0, 0.0, 0.0);
const GOAL: Point2 = Point2::new(60.0, 0.0);

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2> {
    vec![Point2::new(x0, y0), Point2::new(x1, y0), Point2::new(x1, y1), Point2::new(x0, y1)]
}

/// The window for a scenario, built by the mapping core (so dilated as in operation).
fn scenario(name: &str) -> Mapper {
    use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport, VehicleId};
    let mut m = Mapper::new(MappingConfig::default(), &UgvParams::default());
    let walls = match name {
        "open" => vec![],
        // A U opening toward the vehicle, the goal behind its back wall.
        "u_trap" => vec![rect(20.0, -16.0, 21.0, 16.0), rect(-10.0, 15.0, 21.0, 16.0), rect(-10.0, -16.0, 21.0, -15.0)],
        // A 100 m wall across the straight line, open at both ends.
        "line_barrier" => vec![rect(0.0, -50.0, 1.0, 50.0)],
        _ => unreachable!(),
    };
    let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq: 0, stamp_us: 0 };
    for w in walls {
        m.add_obstacle_report(&ObstacleReport { meta, footprint: w, class: ObstacleClass::Wall, confidence: 1.0 })
            .expect("valid wall");
    }
    m.refresh(Point2::default());
    m
}

/// The combined heuristic's field as a `pathfinding` user builds it: `dijkstra_all` from the
/// goal over the coarse cells (same walls, steps and costs as [`DistanceField`]), copied into
/// a dense array.
struct PfField {
    units: Vec<u32>,
    dims: (usize, usize),
    factor: usize,
}

impl PfField {
    fn build(view: &GridView<'_>, goal: (u32, u32), factor: u32) -> Self {
        let g = view.geometry;
        let f = factor as usize;
        let (fw, fh) = (g.width as usize, g.height as usize);
        let (w, h) = (fw.div_ceil(f), fh.div_ceil(f));
        // A coarse cell is a wall when every view cell in it is occupied.
        let mut blocked = vec![true; w * h];
        for (y, row) in view.cells.chunks_exact(fw).enumerate() {
            for (x, &c) in row.iter().enumerate() {
                if c != CellState::Occupied as u8 {
                    blocked[(y / f) * w + x / f] = false;
                }
            }
        }
        let open = |x: i32, y: i32| {
            x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && !blocked[y as usize * w + x as usize]
        };
        let start = ((goal.0 as usize / f) as i32, (goal.1 as usize / f) as i32);
        let reached = pathfinding::directed::dijkstra::dijkstra_all(&start, |&(x, y): &(i32, i32)| {
            let (l, r, d, u) = (open(x - 1, y), open(x + 1, y), open(x, y - 1), open(x, y + 1));
            let mut out = Vec::with_capacity(8);
            for (ok, n) in [(l, (x - 1, y)), (r, (x + 1, y)), (d, (x, y - 1)), (u, (x, y + 1))] {
                if ok {
                    out.push((n, SIDE_UNITS));
                }
            }
            for (ok, n) in
                [(l && d, (x - 1, y - 1)), (r && d, (x + 1, y - 1)), (l && u, (x - 1, y + 1)), (r && u, (x + 1, y + 1))]
            {
                if ok && open(n.0, n.1) {
                    out.push((n, DIAGONAL_UNITS));
                }
            }
            out
        });
        let mut units = vec![UNREACHABLE; w * h];
        units[start.1 as usize * w + start.0 as usize] = 0;
        for ((x, y), (_, d)) in reached {
            units[y as usize * w + x as usize] = d;
        }
        Self { units, dims: (w, h), factor: f }
    }

    /// As [`DistanceField::metres_at`] (the same cell arithmetic).
    fn metres_at(&self, view: &GridView<'_>, p: Point2) -> Option<f64> {
        let g = view.geometry;
        let inv = 1.0 / g.resolution_m;
        let (fx, fy) = ((p.x - g.origin.x) * inv, (p.y - g.origin.y) * inv);
        if !(fx >= 0.0 && fy >= 0.0 && fx < f64::from(g.width) && fy < f64::from(g.height)) {
            return None;
        }
        let inv_f = 1.0 / self.factor as f64;
        let (cx, cy) = ((fx * inv_f) as usize, (fy * inv_f) as usize);
        if cx >= self.dims.0 || cy >= self.dims.1 {
            return None;
        }
        let u = self.units[cy * self.dims.0 + cx];
        (u != UNREACHABLE).then(|| f64::from(u) * g.resolution_m * self.factor as f64 / f64::from(SIDE_UNITS))
    }
}

/// A lattice state for `pathfinding`: equal and hashed by (cell, bin, goal) like the
/// planner's closed set, carrying its continuous pose and its heuristic (computed once,
/// where the successor is generated and pruned when the field cannot reach it).
#[derive(Debug, Clone, Copy)]
struct PfNode {
    key: u64,
    pose: LatticePose,
    h_us: u64,
}

impl PartialEq for PfNode {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl Eq for PfNode {}
impl Hash for PfNode {
    fn hash<H: Hasher>(&self, h: &mut H) {
        self.key.hash(h);
    }
}

const GOAL_BIT: u64 = 1 << 63;

/// What one `pathfinding` search returned.
struct PfResult {
    cost_us: Option<u64>,
    expansions: u32,
}

/// The search through `pathfinding::directed::astar::astar`, costs in microseconds;
/// `field_m` gives the combined heuristic's field distance at a point (unused with the
/// paper's heuristic).
fn pf_search(
    view: &GridView<'_>,
    lattice: &Lattice,
    cfg: &PlannerConfig,
    ugv: &UgvParams,
    mut field_m: impl FnMut(Point2) -> Option<f64>,
) -> PfResult {
    let g = view.geometry;
    let bins = u64::from(lattice.bins());
    let key_of = |x: f64, y: f64, bin: u16| {
        let (cx, cy) = g.cell_of(Point2::new(x, y)).expect("inside");
        (g.index(cx, cy) as u64) * bins + u64::from(bin)
    };
    let combined = cfg.heuristic == HeuristicKind::Combined;
    let h = Heuristic::new(cfg.lambda, ugv.max_speed_mps, GOAL, cfg.goal_tolerance_m);
    let micros = |s: f64| (s * 1e6).round() as u64;
    let mut estimate = |x: f64, y: f64, bin: u16| {
        let heading = lattice.heading_of(bin);
        if combined {
            h.with_field(x, y, heading, field_m(Point2::new(x, y)))
        } else {
            Some(h.paper(x, y, heading))
        }
    };
    // The planner's goal region: the same spine check at the final pose.
    let spine_m = (ugv.length_m - ugv.width_m).max(0.0) / 2.0;
    let region = GoalRegion { point: GOAL, tolerance_m: cfg.goal_tolerance_m, spine_m };
    let bin0 = lattice.bin_of(START.heading_rad);
    let Some(h0) = estimate(START.x, START.y, bin0) else { return PfResult { cost_us: None, expansions: 0 } };
    let pose0 = LatticePose { x: START.x, y: START.y, bin: bin0 };
    let start = PfNode { key: key_of(START.x, START.y, bin0), pose: pose0, h_us: micros(h0) };
    let mut expansions = 0u32;
    let found = pathfinding::directed::astar::astar(
        &start,
        |n: &PfNode| {
            expansions += 1;
            let mut out = Vec::with_capacity(6);
            for p in 0..lattice.primitives(n.pose.bin).len() as u16 {
                let Some(s) = lattice.try_primitive(view, n.pose, p, &region, None) else { continue };
                let pose = LatticePose { x: s.x, y: s.y, bin: s.bin };
                let key = key_of(s.x, s.y, s.bin);
                if s.reaches_goal {
                    out.push((PfNode { key: key | GOAL_BIT, pose, h_us: 0 }, micros(s.cost_s)));
                } else if let Some(est) = estimate(s.x, s.y, s.bin) {
                    out.push((PfNode { key, pose, h_us: micros(est) }, micros(s.cost_s)));
                }
            }
            out
        },
        |n: &PfNode| n.h_us,
        |n: &PfNode| n.key & GOAL_BIT != 0,
    );
    PfResult { cost_us: found.map(|(_, c)| c), expansions }
}

/// Time `f` at least 5 and at most 40 times, stopping after about 3 s (2 runs when
/// `GLIDE_BENCH_QUICK` is set); returns the samples and the last value `f` returned.
fn measure<T: Default>(quick: bool, mut f: impl FnMut() -> T) -> (Samples, T) {
    let (min, max) = if quick { (2, 2) } else { (5, 40) };
    let mut s = Samples::with_capacity(max);
    let t0 = std::time::Instant::now();
    let mut last = T::default();
    while s.len() < max && (s.len() < min || t0.elapsed().as_secs_f64() < 3.0) {
        last = s.time(&mut f);
    }
    (s, last)
}

/// Check that the three fields give the same distances over every cell of `view`.
fn assert_same_fields(view: &GridView<'_>, goal: (u32, u32), start: (u32, u32), factor: u32) {
    let mut full = DistanceField::new();
    full.compute_coarse(view, goal, factor);
    let mut lazy = LazyField::new();
    lazy.reset(view, goal, start, factor);
    let pf = PfField::build(view, goal, factor);
    let g = view.geometry;
    for y in 0..g.height {
        for x in 0..g.width {
            let p = g.center_of(x, y);
            let m = full.metres_at(p);
            assert_eq!(m, lazy.metres_at(view, p), "lazy field at ({x}, {y})");
            assert_eq!(m, pf.metres_at(view, p), "dijkstra_all field at ({x}, {y})");
        }
    }
}

/// One timing's p50 / p95 and the ratio of a baseline's p50 to ours.
fn ratio(theirs: &Samples, ours: &Samples) -> f64 {
    round3(theirs.quantile_us(0.5) / ours.quantile_us(0.5).max(1e-3))
}

fn main() {
    let ugv = UgvParams::default();
    let quick = std::env::var_os("GLIDE_BENCH_QUICK").is_some();
    let filter = std::env::var("GLIDE_BENCH_FILTER").unwrap_or_default();
    let mut cases = Vec::new();
    let mut targets = json!({});
    for name in ["open", "u_trap", "line_barrier"] {
        let mapper = scenario(name);
        let view = mapper.view();
        let goal_cell = view.geometry.cell_of(GOAL).expect("goal inside");
        let start_cell = view.geometry.cell_of(START.position()).expect("start inside");
        assert_same_fields(&view, goal_cell, start_cell, PlannerConfig::default().field_downsample);
        for bins in [16u32, 72] {
            for heuristic in [HeuristicKind::Combined, HeuristicKind::Paper] {
                let h = match heuristic {
                    HeuristicKind::Combined => "combined",
                    HeuristicKind::Paper => "paper",
                };
                if !format!("{name} {bins} {h}").contains(&filter) {
                    continue;
                }
                // Room for the paper's heuristic to flood the whole lattice (6.5 M states at 72 bins).
                let cfg =
                    PlannerConfig { heading_bins: bins, heuristic, max_expansions: 20_000_000, ..Default::default() };
                let factor = cfg.field_downsample;
                let mut planner = Planner::new(cfg.clone(), &ugv);
                let mut poses = Vec::new();
                // Warm-up: the first plan allocates the search buffers.
                let first = planner.plan(&view, START, GOAL, &mut poses);
                assert!(first.found, "{name} {bins} {h}: no path");
                let (ours, expansions) = measure(quick, || {
                    let r = planner.plan(&view, START, GOAL, &mut poses);
                    assert!(r.found);
                    r.stats.expansions
                });
                let settled = planner.field().settled();
                let (ours_search, _) =
                    measure(quick, || planner.plan_on_unchanged_map(&view, START, GOAL, &mut poses).stats.expansions);
                let lattice = planner.lattice().clone();
                let (pf_dijkstra, pf_cost) = measure(quick, || {
                    let field =
                        (heuristic == HeuristicKind::Combined).then(|| PfField::build(&view, goal_cell, factor));
                    let r =
                        pf_search(&view, &lattice, &cfg, &ugv, |p| field.as_ref().and_then(|f| f.metres_at(&view, p)));
                    (r.cost_us.expect("pathfinding found a path"), r.expansions)
                });
                let mut full = DistanceField::new();
                full.compute_coarse(&view, goal_cell, factor);
                let (pf_search_only, _) =
                    measure(quick, || pf_search(&view, &lattice, &cfg, &ugv, |p| full.metres_at(p)).expansions);
                let combined = heuristic == HeuristicKind::Combined;
                // The field variants only differ for the combined heuristic.
                let (pf_lazy, pf_full) = if combined {
                    let mut lazy = LazyField::new();
                    let (pf_lazy, _) = measure(quick, || {
                        lazy.reset(&view, goal_cell, start_cell, factor);
                        pf_search(&view, &lattice, &cfg, &ugv, |p| lazy.metres_at(&view, p)).expansions
                    });
                    let (pf_full, _) = measure(quick, || {
                        full.compute_coarse(&view, goal_cell, factor);
                        pf_search(&view, &lattice, &cfg, &ugv, |p| full.metres_at(p)).expansions
                    });
                    (pf_lazy, pf_full)
                } else {
                    (pf_dijkstra.clone(), pf_dijkstra.clone())
                };
                let (pf_cost_us, pf_expansions) = pf_cost;
                let vs_dijkstra = ratio(&pf_dijkstra, &ours);
                let vs_lazy = ratio(&pf_lazy, &ours);
                let vs_full = ratio(&pf_full, &ours);
                let vs_search = ratio(&pf_search_only, &ours_search);
                if name == "u_trap" && bins == 16 && combined {
                    targets = json!({
                        "u_trap_16_combined_p95_us": round3(ours.quantile_us(0.95)),
                        "p95_target_us": 5000.0,
                        "speedup_vs_pathfinding_dijkstra_all_field": vs_dijkstra,
                        "speedup_vs_pathfinding_shared_lazy_field": vs_lazy,
                        "speedup_vs_pathfinding_shared_full_field": vs_full,
                        "search_only_speedup_vs_pathfinding": vs_search,
                        "speedup_target": 5.0,
                    });
                }
                eprintln!(
                    "{name:>12} {bins:>2} {h:>8}: ours p50 {:>9.1} p95 {:>9.1} us ({expansions} exp, {settled} field cells) search {:>9.1} | pathfinding ({pf_expansions} exp) dijkstra_all {:>9.1} lazy {:>9.1} full {:>9.1} search {:>9.1} | x{vs_dijkstra:.1} x{vs_lazy:.1} x{vs_full:.1} search x{vs_search:.1}",
                    ours.quantile_us(0.5),
                    ours.quantile_us(0.95),
                    ours_search.quantile_us(0.5),
                    pf_dijkstra.quantile_us(0.5),
                    pf_lazy.quantile_us(0.5),
                    pf_full.quantile_us(0.5),
                    pf_search_only.quantile_us(0.5),
                );
                let plan = glide_messages::local::Plan {
                    seq: 0,
                    stamp_us: 0,
                    target: GOAL,
                    goal: GOAL,
                    status: glide_messages::local::PlanStatus::ReachesGoal,
                    poses: poses.clone(),
                };
                cases.push(json!({
                    "scenario": name,
                    "bins": bins,
                    "heuristic": h,
                    "path_m": round3(plan.length_m()),
                    "cost_s": round3(first.cost_s),
                    "pathfinding_cost_s": round3(pf_cost_us as f64 * 1e-6),
                    "ours": ours.summary(),
                    "ours_search_only": ours_search.summary(),
                    "expansions": expansions,
                    "field_cells_settled": settled,
                    "pathfinding_dijkstra_all_field": pf_dijkstra.summary(),
                    "pathfinding_shared_lazy_field": pf_lazy.summary(),
                    "pathfinding_shared_full_field": pf_full.summary(),
                    "pathfinding_search_only": pf_search_only.summary(),
                    "pathfinding_expansions": pf_expansions,
                    "speedup_vs_dijkstra_all_field_p50": vs_dijkstra,
                    "speedup_vs_shared_lazy_field_p50": vs_lazy,
                    "speedup_vs_shared_full_field_p50": vs_full,
                    "search_speedup_p50": vs_search,
                }));
            }
        }
    }
    // The distance field alone on the U-trap window: the full one (the victim ordering's
    // building block), the lazy one grown from the goal to the start (the least a plan
    // asks for), and `pathfinding`'s `dijkstra_all`.
    let mapper = scenario("u_trap");
    let view = mapper.view();
    let goal_cell = view.geometry.cell_of(GOAL).expect("goal inside");
    let start_cell = view.geometry.cell_of(START.position()).expect("start inside");
    let mut field = DistanceField::new();
    let (fine, _) = measure(quick, || field.compute(&view, goal_cell));
    let (coarse, _) = measure(quick, || field.compute_coarse(&view, goal_cell, 2));
    let mut lazy = LazyField::new();
    let (lazy_t, lazy_cells) = measure(quick, || {
        lazy.reset(&view, goal_cell, start_cell, 2);
        lazy.units_at_cell(&view, start_cell.0, start_cell.1);
        lazy.settled()
    });
    let (dijkstra_all, _) = measure(quick, || PfField::build(&view, goal_cell, 2).units.len());
    eprintln!(
        "distance field p50: full {:.1} us, coarse x2 {:.1} us, lazy x2 to the start {:.1} us ({lazy_cells} cells), dijkstra_all x2 {:.1} us",
        fine.quantile_us(0.5),
        coarse.quantile_us(0.5),
        lazy_t.quantile_us(0.5),
        dijkstra_all.quantile_us(0.5)
    );
    let fields = json!({
        "full_resolution": fine.summary(),
        "coarse_x2": coarse.summary(),
        "lazy_x2_goal_to_start": lazy_t.summary(),
        "lazy_x2_goal_to_start_cells": lazy_cells,
        "dijkstra_all_x2": dijkstra_all.summary(),
    });
    print_summary(
        "planner",
        json!({ "window": "300x300@0.5m", "cases": cases, "distance_field": fields, "targets": targets }),
    );
}
