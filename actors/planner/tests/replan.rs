//! The replan rule, and an unknown U-trap entered (the 10 m LiDAR window sees its back
//! wall too late for the turning radius) and escaped once a scout reveals it.

mod support;

use glide_mapping::{LidarWindow, Mapper, MappingConfig};
use glide_messages::geometry::{CellBox, Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::local::{MapChange, Plan, PlanStatus};
use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport, VehicleId};
use glide_params::UgvParams;
use glide_planner::{Planner, PlannerConfig, ReplanReason, ReplanRule};
use support::Grid;

fn straight_plan(grid: &Grid) -> Plan {
    let mut p = Planner::new(PlannerConfig::default(), &UgvParams::default());
    let (plan, _) = p.plan_to_victim(&grid.view(), Pose2::new(0.0, 0.0, 0.0), Point2::new(40.0, 0.0), 1, 0);
    assert_eq!(plan.status, PlanStatus::ReachesGoal);
    plan
}

fn change(b: CellBox) -> MapChange {
    MapChange { seq: 2, changed: b, new_obstacles: true }
}

/// The window box of the cells whose centre lies in the ENU box.
fn box_of(grid: &Grid, x0: f64, y0: f64, x1: f64, y1: f64) -> CellBox {
    let g = grid.geometry;
    let (a, b) = (g.cell_of(Point2::new(x0, y0)).unwrap(), g.cell_of(Point2::new(x1, y1)).unwrap());
    CellBox { x0: a.0, y0: a.1, x1: b.0 + 1, y1: b.1 + 1 }
}

#[test]
fn an_obstacle_off_the_path_triggers_no_replan_one_on_it_does() {
    let mut grid = Grid::window();
    let plan = straight_plan(&grid);
    let rule = ReplanRule::new(&PlannerConfig::default());
    let at = Pose2::new(0.0, 0.0, 0.0);
    // Off the path: 10 m to the side.
    grid.block(20.0, 10.0, 22.0, 12.0);
    let off = change(box_of(&grid, 20.0, 10.0, 22.0, 12.0));
    assert_eq!(rule.on_map_change(Some(&plan), at, &off, &grid.view()), None);
    // Free space revealed on the path: no new obstacles, no replan.
    let freed = MapChange { new_obstacles: false, ..change(box_of(&grid, 0.0, -5.0, 40.0, 5.0)) };
    assert_eq!(rule.on_map_change(Some(&plan), at, &freed, &grid.view()), None);
    // On the path.
    grid.block(20.0, -1.0, 22.0, 1.0);
    let on = change(box_of(&grid, 20.0, -1.0, 22.0, 1.0));
    assert_eq!(rule.on_map_change(Some(&plan), at, &on, &grid.view()), Some(ReplanReason::PathBlocked));
    // Behind the vehicle it no longer matters.
    let past = Pose2::new(30.0, 0.0, 0.0);
    assert_eq!(rule.on_map_change(Some(&plan), past, &on, &grid.view()), None);
    // A change box that covers the path but whose new obstacle is elsewhere: no replan.
    let wide = change(box_of(&grid, 0.0, -15.0, 19.0, 15.0));
    grid.block(10.0, -12.0, 11.0, -11.0);
    assert_eq!(rule.on_map_change(Some(&plan), at, &wide, &grid.view()), None);
    // An obstacle grazing the path (0.5 m beside it) only counts with a clearance margin.
    let y = plan.poses.iter().find(|p| p.x > 12.0).unwrap().y;
    grid.block(12.0, y + 0.5, 13.0, y + 2.0);
    let graze = change(box_of(&grid, 12.0, y + 0.5, 13.0, y + 2.0));
    assert_eq!(rule.on_map_change(Some(&plan), at, &graze, &grid.view()), None);
    let careful = ReplanRule::new(&PlannerConfig { replan_clearance_m: 1.0, ..Default::default() });
    assert_eq!(careful.on_map_change(Some(&plan), at, &graze, &grid.view()), Some(ReplanReason::PathBlocked));
}

#[test]
fn leaving_the_path_or_nearing_a_proxy_goal_triggers_a_replan() {
    let grid = Grid::window();
    let mut plan = straight_plan(&grid);
    let rule = ReplanRule::new(&PlannerConfig::default());
    assert_eq!(rule.on_pose(Some(&plan), Pose2::new(10.0, 1.0, 0.0)), None);
    assert_eq!(rule.on_pose(Some(&plan), Pose2::new(10.0, 3.0, 0.0)), Some(ReplanReason::OffPath));
    assert_eq!(rule.on_pose(None, Pose2::default()), Some(ReplanReason::NoPlan));
    plan.status = PlanStatus::ReachesProxyGoal;
    assert_eq!(rule.on_pose(Some(&plan), Pose2::new(10.0, 0.0, 0.0)), None);
    assert_eq!(rule.on_pose(Some(&plan), Pose2::new(30.0, 0.0, 0.0)), Some(ReplanReason::ProxyNearlyReached));
    assert_eq!(rule.on_victim_added(), ReplanReason::VictimAdded);
}

/// The world: a U opening toward the vehicle (west), inner half-width 8 m, back wall at
/// x = 30, arms 18 m long; the victim behind it.
fn world_occupied(p: Point2) -> bool {
    let back = (30.0..=31.0).contains(&p.x) && p.y.abs() <= 9.0;
    let arm = (12.0..=31.0).contains(&p.x) && (8.0..=9.0).contains(&p.y.abs());
    back || arm
}

/// The U's three walls as polygons (what a scout reports).
fn u_polygons() -> Vec<Vec<Point2>> {
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        vec![Point2::new(x0, y0), Point2::new(x1, y0), Point2::new(x1, y1), Point2::new(x0, y1)]
    };
    vec![rect(30.0, -9.0, 31.0, 9.0), rect(12.0, 8.0, 31.0, 9.0), rect(12.0, -9.0, 31.0, -8.0)]
}

/// A 10 x 10 m LiDAR window around the vehicle: occupied where the world is, free elsewhere.
fn lidar(at: Point2) -> LidarWindow {
    let origin = Point2::new((at.x / 0.5).floor() * 0.5 - 5.0, (at.y / 0.5).floor() * 0.5 - 5.0);
    let mut w = LidarWindow::new(GridGeometry { origin, resolution_m: 0.5, width: 20, height: 20 });
    for y in 0..20 {
        for x in 0..20 {
            let c = w.geometry.center_of(x, y);
            w.set(x, y, if world_occupied(c) { CellState::Occupied } else { CellState::Free });
        }
    }
    w
}

#[test]
fn an_unknown_u_trap_is_entered_and_escaped_once_revealed() {
    let ugv = UgvParams::default();
    let mut mapper = Mapper::new(MappingConfig::default(), &ugv);
    let cfg = PlannerConfig::default();
    let rule = ReplanRule::new(&cfg);
    let mut planner = Planner::new(cfg, &ugv);
    let victim = Point2::new(45.0, 0.0);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    mapper.add_lidar(&lidar(pose.position())).unwrap();
    mapper.refresh(pose.position());
    let (mut plan, _) = planner.plan_to_victim(&mapper.view(), pose, victim, 1, 0);
    assert_eq!(plan.status, PlanStatus::ReachesGoal);
    let mut replans = 0;
    let mut deepest_x: f64 = 0.0;
    let mut revealed = false;
    let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq: 1, stamp_us: 0 };
    for step in 0..2000 {
        if pose.position().distance(victim) <= 1.5 {
            assert!(revealed && replans >= 1, "the U must have forced a replan");
            assert!(deepest_x > 12.0, "the vehicle entered the U (got to x = {deepest_x})");
            return;
        }
        // Drive two poses (about a metre) along the plan.
        let (i, _) = glide_planner::nearest_pose(&plan.poses, pose.position()).unwrap();
        pose = plan.poses[(i + 2).min(plan.poses.len() - 1)];
        assert!(!world_occupied(pose.position()), "collided at {pose:?}");
        deepest_x = deepest_x.max(pose.x);
        mapper.add_lidar(&lidar(pose.position())).unwrap();
        if pose.x > 13.0 && !revealed {
            // A scout flies over: the whole U arrives as obstacle reports. One metre into the
            // U the cart can still turn inside it (16 m between the walls, each dilated by
            // the half-width plus the margin); a few metres deeper it could not without
            // reversing.
            for poly in u_polygons() {
                mapper
                    .add_obstacle_report(&ObstacleReport {
                        meta,
                        footprint: poly,
                        class: ObstacleClass::Wall,
                        confidence: 1.0,
                    })
                    .unwrap();
            }
            revealed = true;
        }
        let mut reason = rule.on_pose(Some(&plan), pose);
        if let Some(c) = mapper.refresh(pose.position()) {
            reason = reason.or(rule.on_map_change(Some(&plan), pose, &c, &mapper.view()));
        }
        if reason.is_some() {
            replans += 1;
            let (p, _) = planner.plan_to_victim(&mapper.view(), pose, victim, step + 2, 0);
            assert_ne!(p.status, PlanStatus::NoPath, "no path at {pose:?} after {replans} replans");
            plan = p;
        }
    }
    panic!("the vehicle never reached the victim (at {pose:?}, {replans} replans)");
}
