//! The planner's behaviour: obstacles avoided, turning radius respected, proxy goals,
//! no-path reported.

mod support;

use std::f64::consts::PI;

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry, GridView};
use glide_messages::local::PlanStatus;
use glide_params::UgvParams;
use glide_planner::lattice::wrap;
use glide_planner::{proxy_goal, GoalKind, HeuristicKind, Planner, PlannerConfig};
use proptest::prelude::*;
use support::Grid;

/// Every pose's cell is not occupied, and every step bends no tighter than the turning
/// radius and follows the heading (no sideways jumps).
fn assert_feasible(view: &GridView<'_>, poses: &[Pose2], radius_m: f64) {
    for p in poses.iter().skip(1) {
        assert_ne!(view.state_at(p.position()), CellState::Occupied, "pose {p:?} is in an obstacle");
    }
    for w in poses.windows(2) {
        let ds = w[0].position().distance(w[1].position());
        assert!(ds > 1e-6 && ds < 1.0, "step of {ds} m");
        let dth = wrap(w[1].heading_rad - w[0].heading_rad).abs();
        assert!(dth / ds <= 1.0 / radius_m * 1.02 + 1e-9, "curvature {} above 1/R", dth / ds);
        let chord = (w[1].y - w[0].y).atan2(w[1].x - w[0].x);
        let mid = w[0].heading_rad + wrap(w[1].heading_rad - w[0].heading_rad) / 2.0;
        assert!(wrap(chord - mid).abs() < 0.05, "step does not follow the heading");
    }
}

fn planner(bins: u32, heuristic: HeuristicKind) -> Planner {
    Planner::new(PlannerConfig { heading_bins: bins, heuristic, ..Default::default() }, &UgvParams::default())
}

/// The body centre's full-lock radius: what a drivable path of centre poses must respect.
fn radius() -> f64 {
    let p = UgvParams::default();
    p.centre_turning_radius_m(p.max_road_wheel_angle_deg)
}

#[test]
fn open_map_path_reaches_the_goal() {
    let grid = Grid::window();
    for (bins, h) in [(16, HeuristicKind::Combined), (16, HeuristicKind::Paper), (72, HeuristicKind::Combined)] {
        let mut p = planner(bins, h);
        let (plan, stats) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(40.0, 20.0), 7, 9);
        assert_eq!(plan.status, PlanStatus::ReachesGoal, "{bins} bins {h:?}");
        assert_eq!((plan.seq, plan.stamp_us), (7, 9));
        assert!(plan.poses.last().unwrap().position().distance(Point2::new(40.0, 20.0)) <= 1.0);
        assert!(plan.length_m() < 44.72 * 1.15, "length {}", plan.length_m());
        assert!(stats.expansions > 0);
        assert_feasible(&grid.view(), &plan.poses, radius());
    }
}

#[test]
fn known_u_trap_is_planned_around() {
    let mut grid = Grid::window();
    // Victim behind a U that opens toward the vehicle: the straight line runs into it.
    grid.u_trap(20.0, 12.0, 5.0);
    for h in [HeuristicKind::Combined, HeuristicKind::Paper] {
        let mut p = planner(16, h);
        let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(35.0, 0.0), 1, 0);
        assert_eq!(plan.status, PlanStatus::ReachesGoal, "{h:?}");
        assert_feasible(&grid.view(), &plan.poses, radius());
        // It goes round an arm: somewhere it is beyond the U's outer half-width.
        assert!(plan.poses.iter().any(|q| q.y.abs() > 6.0));
    }
}

#[test]
fn no_path_is_reported_not_panicked() {
    let mut grid = Grid::window();
    // A closed box around the victim.
    grid.block(20.0, -5.0, 21.0, 5.0);
    grid.block(29.0, -5.0, 30.0, 5.0);
    grid.block(20.0, -5.0, 30.0, -4.0);
    grid.block(20.0, 4.0, 30.0, 5.0);
    for h in [HeuristicKind::Combined, HeuristicKind::Paper] {
        let cfg = PlannerConfig { heuristic: h, max_expansions: 200_000, ..Default::default() };
        let mut p = Planner::new(cfg, &UgvParams::default());
        let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(25.0, 0.0), 1, 0);
        assert_eq!(plan.status, PlanStatus::NoPath, "{h:?}");
        assert!(plan.poses.is_empty());
    }
    let mut p = planner(16, HeuristicKind::Combined);
    let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(f64::NAN, 0.0, 0.0), Point2::new(25.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::NoPath);
    // A grid no mapping makes (found by the isolated_planner fuzz target: a microscopic cell
    // size asked for a lattice of 10^300 samples) is no path, not an allocation failure.
    let cells = [0u8; 100];
    let origin = Point2::new(0.0, 0.0);
    let tiny =
        GridView { geometry: GridGeometry { origin, resolution_m: 1e-300, width: 10, height: 10 }, cells: &cells };
    let (plan, _) = p.plan_to_victim(&tiny, Pose2::new(0.0, 0.0, 0.0), Point2::new(0.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::NoPath);
}

#[test]
fn victim_outside_the_window_gets_a_proxy_plan() {
    let grid = Grid::window();
    let mut p = planner(16, HeuristicKind::Combined);
    let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(500.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::ReachesProxyGoal);
    assert!((plan.goal.x - 74.75).abs() < 1e-9 && plan.goal.y.abs() < 1e-9);
    assert_feasible(&grid.view(), &plan.poses, radius());
}

#[test]
fn goal_inside_a_dilation_moves_to_the_nearest_open_cell() {
    let mut grid = Grid::window();
    grid.block(29.0, -1.0, 31.0, 1.0);
    let mut p = planner(16, HeuristicKind::Combined);
    let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(30.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::ReachesGoal);
    assert!(plan.goal.distance(Point2::new(30.0, 0.0)) <= 3.0);
    assert_ne!(grid.view().state_at(plan.goal), CellState::Occupied);
}

#[test]
fn a_vehicle_inside_a_margin_escapes_it() {
    let mut grid = Grid::window();
    grid.block(-1.0, -1.0, 0.6, 1.0);
    let mut p = planner(16, HeuristicKind::Combined);
    let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(20.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::ReachesGoal);
}

#[test]
fn search_buffers_are_reused_across_window_sizes() {
    let mut p = planner(16, HeuristicKind::Combined);
    let small = Grid::new(20, 20, Point2::new(-5.0, -5.0));
    let big = Grid::window();
    for _ in 0..2 {
        let (a, _) = p.plan_to_victim(&small.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(3.0, 0.0), 1, 0);
        assert_eq!(a.status, PlanStatus::ReachesGoal);
        let (b, _) = p.plan_to_victim(&big.view(), Pose2::new(0.0, 0.0, PI / 2.0), Point2::new(0.0, 30.0), 1, 0);
        assert_eq!(b.status, PlanStatus::ReachesGoal);
    }
}

// --- proxy-goal projection -------------------------------------------------------------

#[test]
fn proxy_goal_inside_is_the_victim() {
    let grid = Grid::window();
    let g = proxy_goal(&grid.view(), Point2::new(0.0, 0.0), Point2::new(10.0, -20.0)).unwrap();
    assert_eq!(g.kind, GoalKind::Victim);
    assert_eq!(g.point, Point2::new(10.0, -20.0));
}

#[test]
fn proxy_goal_outside_lies_on_the_boundary_along_the_ray() {
    let grid = Grid::window();
    let ego = Point2::new(10.0, 0.0);
    let victim = Point2::new(-200.0, 105.0);
    let g = proxy_goal(&grid.view(), ego, victim).unwrap();
    assert_eq!(g.kind, GoalKind::Proxy);
    assert_eq!(g.cell.0, 0, "west boundary column");
    // On the ego → victim line.
    let (d1, d2) = ((victim.x - ego.x, victim.y - ego.y), (g.point.x - ego.x, g.point.y - ego.y));
    assert!((d1.0 * d2.1 - d1.1 * d2.0).abs() < 1e-6);
    assert_eq!(grid.view().geometry.cell_of(g.point), Some(g.cell));
}

#[test]
fn proxy_goal_beyond_a_corner_is_the_corner_cell() {
    let grid = Grid::window();
    let g = proxy_goal(&grid.view(), Point2::new(0.0, 0.0), Point2::new(300.0, 300.0)).unwrap();
    assert_eq!(g.kind, GoalKind::Proxy);
    assert_eq!(g.cell, (299, 299));
    let g = proxy_goal(&grid.view(), Point2::new(0.0, 0.0), Point2::new(-1000.0, -1000.0)).unwrap();
    assert_eq!(g.cell, (0, 0));
}

#[test]
fn proxy_goal_behind_an_occupied_boundary_cell_moves_to_the_nearest_free_one() {
    let mut grid = Grid::window();
    // Occupy the east boundary column from y = -3 to y = +3.
    grid.block(74.5, -3.0, 75.0, 3.0);
    let g = proxy_goal(&grid.view(), Point2::new(0.0, 0.0), Point2::new(200.0, 0.0)).unwrap();
    assert_eq!(g.kind, GoalKind::Proxy);
    assert_ne!(grid.view().state(g.cell.0, g.cell.1), CellState::Occupied);
    assert_eq!(g.cell.0, 299, "still on the east edge");
    assert!((g.point.y.abs() - 3.25).abs() < 1e-9, "nearest free cell just past the block: {:?}", g.point);
    // A fully occupied boundary has no proxy.
    let mut walled = Grid::new(10, 10, Point2::new(-2.5, -2.5));
    for i in 0..10 {
        for (x, y) in [(i, 0), (i, 9), (0, i), (9, i)] {
            walled.set(x, y, CellState::Occupied);
        }
    }
    assert!(proxy_goal(&walled.view(), Point2::new(0.0, 0.0), Point2::new(50.0, 0.0)).is_none());
}

// --- property: random maps -------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// On random maps of boxes, a returned path never crosses an occupied cell and bends no
    /// tighter than the turning radius.
    #[test]
    fn paths_on_random_maps_are_collision_free_and_drivable(
        boxes in proptest::collection::vec((-25.0..25.0f64, -25.0..25.0f64, 0.5..6.0f64, 0.5..6.0f64), 0..25),
        goal in (-28.0..28.0f64, -28.0..28.0f64),
        heading_bin in 0u32..16,
        bins in prop_oneof![Just(16u32), Just(32u32)],
        paper in any::<bool>(),
    ) {
        let mut grid = Grid::new(120, 120, Point2::new(-30.0, -30.0));
        for (x, y, w, h) in boxes {
            // Keep the start clear so the escape rule is not exercised here.
            if x.abs() < 3.0 + w && y.abs() < 3.0 + h {
                continue;
            }
            grid.block(x, y, x + w, y + h);
        }
        let heuristic = if paper { HeuristicKind::Paper } else { HeuristicKind::Combined };
        let cfg = PlannerConfig { heading_bins: bins, heuristic, max_expansions: 100_000, ..Default::default() };
        let mut p = Planner::new(cfg, &UgvParams::default());
        let start = Pose2::new(0.0, 0.0, f64::from(heading_bin) * PI / 8.0);
        let (plan, _) = p.plan_to_victim(&grid.view(), start, Point2::new(goal.0, goal.1), 1, 0);
        match plan.status {
            PlanStatus::ReachesGoal => {
                prop_assert!(plan.poses.last().unwrap().position().distance(plan.goal) <= 1.0 + 1e-9);
                assert_feasible(&grid.view(), &plan.poses, radius());
            }
            PlanStatus::NoPath => prop_assert!(plan.poses.is_empty()),
            other => prop_assert!(false, "unexpected status {:?}", other),
        }
    }
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![4 => -200.0..200.0f64, 1 => any::<f64>(), 1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(1e300)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any start pose and victim: a plan or `NoPath`, never a panic.
    #[test]
    fn wild_poses_and_victims_never_panic(s in (wild(), wild(), wild()), v in (wild(), wild())) {
        let mut grid = Grid::new(60, 60, Point2::new(-15.0, -15.0));
        grid.block(5.0, -10.0, 6.0, 10.0);
        let cfg = PlannerConfig { max_expansions: 5_000, ..Default::default() };
        let mut p = Planner::new(cfg, &UgvParams::default());
        let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(s.0, s.1, s.2), Point2::new(v.0, v.1), 1, 0);
        prop_assert!(plan.status != PlanStatus::NoPath || plan.poses.is_empty());
    }
}
