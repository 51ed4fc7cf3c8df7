//! The judge's own checks of the mission's boundaries on the true world: whether a
//! standoff arrival was the closest the vehicle could get, and whether a victim given up as
//! unreachable truly was. Nothing here shares code with the vehicle's map or planner.

use std::collections::VecDeque;

use glide_messages::geometry::Point2;
use glide_params::UgvParams;

use crate::geometry;
use crate::{TruthGrid, World};

/// Sample spacing of candidate body centres, metres.
const SAMPLE_M: f64 = 0.25;
/// Headings tried at each candidate centre.
const HEADINGS: u32 = 16;

/// Whether some pose with its body centre within `radius_m` of `victim` is drivable on the
/// true world: the centre keeps `ugv.width_m / 2 + margin_m` from every obstacle (the
/// clearance the vehicle plans with, `margin_m` including its map's rasterisation), and at
/// some heading the footprint touches no obstacle and stays inside the operating area.
pub fn drivable_within(world: &World, ugv: &UgvParams, margin_m: f64, victim: Point2, radius_m: f64) -> bool {
    let n = (radius_m / SAMPLE_M).ceil() as i32;
    let keep = ugv.width_m / 2.0 + margin_m;
    for j in -n..=n {
        for i in -n..=n {
            let c = Point2::new(victim.x + f64::from(i) * SAMPLE_M, victim.y + f64::from(j) * SAMPLE_M);
            if c.distance(victim) > radius_m || world.clearance(c) < keep || !world.area.contains(c) {
                continue;
            }
            let fits = (0..HEADINGS).any(|k| {
                let h = f64::from(k) * std::f64::consts::TAU / f64::from(HEADINGS);
                let body = geometry::rectangle(c, ugv.length_m, ugv.width_m, h);
                world.inside_area(&body) && !world.collides(&body)
            });
            if fits {
                return true;
            }
        }
    }
    false
}

/// Whether no drivable way joins `from` to anywhere within `radius_m` of `victim`: over
/// the true obstacles grown by the vehicle's half-width plus `margin_m` (the clearance it
/// plans with), at 0.5 m, inside the operating area, 4-connected. The search starts from
/// every open cell within a cell and a half of `from` (the vehicle may stand within the
/// growth of an obstacle it is beside).
pub fn truly_unreachable(
    world: &World,
    ugv: &UgvParams,
    margin_m: f64,
    from: Point2,
    victim: Point2,
    radius_m: f64,
) -> bool {
    let mut grid = TruthGrid::dilated(world, 0.5, ugv.width_m / 2.0 + margin_m);
    let res = grid.resolution_m;
    let centre =
        |i: usize, g: &TruthGrid| Point2::new(((i % g.width) as f64 + 0.5) * res, ((i / g.width) as f64 + 0.5) * res);
    for i in 0..grid.cells.len() {
        if !world.area.contains(centre(i, &grid)) {
            grid.cells[i] = true;
        }
    }
    let mut seen = vec![false; grid.cells.len()];
    let mut queue = VecDeque::new();
    for (i, blocked) in grid.cells.iter().enumerate() {
        if !blocked && centre(i, &grid).distance(from) <= 1.5 * res {
            seen[i] = true;
            queue.push_back(i);
        }
    }
    while let Some(i) = queue.pop_front() {
        if centre(i, &grid).distance(victim) <= radius_m {
            return false;
        }
        let (x, y) = (i % grid.width, i / grid.width);
        let mut neighbours = [None; 4];
        if x > 0 {
            neighbours[0] = Some(i - 1);
        }
        if x + 1 < grid.width {
            neighbours[1] = Some(i + 1);
        }
        if y > 0 {
            neighbours[2] = Some(i - grid.width);
        }
        if y + 1 < grid.height {
            neighbours[3] = Some(i + grid.width);
        }
        for j in neighbours.into_iter().flatten() {
            if !seen[j] && !grid.cells[j] {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{ObstacleEntry, StartEntry, VictimEntry, WorldFile};

    fn world(obstacles: Vec<ObstacleEntry>) -> World {
        World::from_file(&WorldFile {
            name: "t".into(),
            bounds_m: [40.0, 40.0],
            start: StartEntry { x: 20.0, y: 35.0, heading_deg: -90.0 },
            victims: vec![VictimEntry { x: 20.0, y: 20.0 }],
            obstacles,
            area: None,
        })
    }

    #[test]
    fn a_victim_beside_a_wall_has_a_drivable_pose_near_it_one_inside_a_pillar_box_does_not() {
        let ugv = UgvParams::default();
        let wall = world(vec![ObstacleEntry::rectangle(Point2::new(20.0, 18.25), 12.0, 1.5, 0.0)]);
        assert!(drivable_within(&wall, &ugv, 0.5, Point2::new(20.0, 20.0), 2.0));
        assert!(!truly_unreachable(&wall, &ugv, 0.5, Point2::new(20.0, 35.0), Point2::new(20.0, 20.0), 2.0));
        let walls = |c: [f64; 2], l: f64, yaw: f64| ObstacleEntry::rectangle(Point2::new(c[0], c[1]), l, 1.5, yaw);
        let boxed = world(vec![
            walls([20.0, 25.0], 12.0, 0.0),
            walls([20.0, 15.0], 12.0, 0.0),
            walls([14.75, 20.0], 8.5, 90.0),
            walls([25.25, 20.0], 8.5, 90.0),
        ]);
        assert!(truly_unreachable(&boxed, &ugv, 0.5, Point2::new(20.0, 35.0), Point2::new(20.0, 20.0), 5.0));
        // From inside the box, the victim is right there.
        assert!(!truly_unreachable(&boxed, &ugv, 0.5, Point2::new(20.0, 21.0), Point2::new(20.0, 20.0), 2.0));
    }

    #[test]
    fn a_wall_across_the_area_cuts_it_in_two() {
        let ugv = UgvParams::default();
        let across = world(vec![ObstacleEntry::rectangle(Point2::new(20.0, 28.0), 40.0, 1.5, 0.0)]);
        assert!(truly_unreachable(&across, &ugv, 0.5, Point2::new(20.0, 35.0), Point2::new(20.0, 20.0), 5.0));
        let gap = world(vec![ObstacleEntry::rectangle(Point2::new(16.0, 28.0), 32.0, 1.5, 0.0)]);
        assert!(!truly_unreachable(&gap, &ugv, 0.5, Point2::new(20.0, 35.0), Point2::new(20.0, 20.0), 2.0));
    }
}
