//! When the ordering core computes a matrix: on victim changes at once, on new obstacles
//! within a cell of a leg of the current order at most every `min_recompute_s`, never for
//! one victim. Every case counts matrices with `Ordering::recomputations`; time is the
//! `now_us` each update is given.

use std::collections::HashSet;

use glide_messages::geometry::CellBox;
use glide_messages::grid::{GridGeometry, GridView};
use glide_messages::local::MapChange;
use glide_messages::Point2;
use glide_ordering::{Method, Ordering, OrderingConfig};
use glide_params::UgvParams;

const RES: f64 = 0.5;
const W: u32 = 120;
const H: u32 = 80;
const SECOND: u64 = 1_000_000;

/// A mission map (occupied cells of a world lattice at `RES`, anchored at the ENU origin)
/// seen through a planning window that can recentre, as the mapper publishes it.
struct World {
    occupied: HashSet<(i64, i64)>,
    origin: (i64, i64),
    cells: Vec<u8>,
    seq: u64,
}

impl World {
    fn new() -> Self {
        let mut w = World { occupied: HashSet::new(), origin: (0, 0), cells: Vec::new(), seq: 0 };
        w.render();
        w
    }

    fn geometry(&self) -> GridGeometry {
        let origin = Point2::new(self.origin.0 as f64 * RES, self.origin.1 as f64 * RES);
        GridGeometry { origin, resolution_m: RES, width: W, height: H }
    }

    fn view(&self) -> GridView<'_> {
        GridView::new(self.geometry(), &self.cells).unwrap()
    }

    fn render(&mut self) {
        let (ox, oy) = self.origin;
        self.cells = (0..H as i64)
            .flat_map(|y| (0..W as i64).map(move |x| (ox + x, oy + y)))
            .map(|k| if self.occupied.contains(&k) { 2 } else { 1 })
            .collect();
    }

    fn is_occupied(&self, (x, y): (u32, u32)) -> bool {
        self.occupied.contains(&(self.origin.0 + i64::from(x), self.origin.1 + i64::from(y)))
    }

    /// Occupy window cells and return the change notice (the box of those cells).
    fn occupy(&mut self, window_cells: &[(u32, u32)]) -> MapChange {
        let mut changed = CellBox::EMPTY;
        for &(x, y) in window_cells {
            self.occupied.insert((self.origin.0 + i64::from(x), self.origin.1 + i64::from(y)));
            changed.include(x, y);
        }
        self.render();
        self.seq += 1;
        MapChange { seq: self.seq, changed, new_obstacles: true }
    }

    /// Free window cells (no new obstacle).
    fn free(&mut self, window_cells: &[(u32, u32)]) -> MapChange {
        let mut changed = CellBox::EMPTY;
        for &(x, y) in window_cells {
            self.occupied.remove(&(self.origin.0 + i64::from(x), self.origin.1 + i64::from(y)));
            changed.include(x, y);
        }
        self.render();
        self.seq += 1;
        MapChange { seq: self.seq, changed, new_obstacles: false }
    }

    /// Move the window by whole cells: the mapper redraws it all.
    fn recentre(&mut self, dx: i64, dy: i64, new_obstacles: bool) -> MapChange {
        self.origin = (self.origin.0 + dx, self.origin.1 + dy);
        self.render();
        self.seq += 1;
        MapChange { seq: self.seq, changed: CellBox { x0: 0, y0: 0, x1: W, y1: H }, new_obstacles }
    }
}

const VEHICLE: Point2 = Point2::new(30.25, 35.25);

fn victims() -> Vec<Point2> {
    vec![Point2::new(10.25, 10.25), Point2::new(50.25, 10.25)]
}

fn ordering(config: OrderingConfig) -> Ordering {
    Ordering::new(config, &UgvParams::default())
}

/// The window cells of every leg of the current order.
fn leg_cells(o: &Ordering, g: GridGeometry) -> Vec<(u32, u32)> {
    o.legs().iter().flatten().filter_map(|p| g.cell_of(*p)).collect()
}

/// Chebyshev distance, in cells, from `cell` to the nearest leg cell.
fn distance_to_legs(o: &Ordering, g: GridGeometry, cell: (u32, u32)) -> u32 {
    leg_cells(o, g).iter().map(|c| c.0.abs_diff(cell.0).max(c.1.abs_diff(cell.1))).min().unwrap()
}

/// The middle cell of leg `k`.
fn middle_of_leg(o: &Ordering, g: GridGeometry, k: usize) -> (u32, u32) {
    let leg = &o.legs()[k];
    g.cell_of(leg[leg.len() / 2]).unwrap()
}

/// A free cell exactly `d` cells (Chebyshev) from the nearest leg, near the middle of
/// leg `k`.
fn cell_at_distance(o: &Ordering, world: &World, k: usize, d: u32) -> (u32, u32) {
    let g = world.geometry();
    let (cx, cy) = middle_of_leg(o, g, k);
    let d = d as i64;
    let offsets = [(d, d), (-d, -d), (d, -d), (-d, d), (d, 0), (-d, 0), (0, d), (0, -d)];
    offsets
        .iter()
        .map(|(dx, dy)| ((cx as i64 + dx) as u32, (cy as i64 + dy) as u32))
        .find(|&c| distance_to_legs(o, g, c) == d as u32 && !world.is_occupied(c))
        .expect("some free cell at that distance")
}

/// An ordering with its first order on an empty map at time 0.
fn started(world: &World, config: OrderingConfig) -> Ordering {
    let mut o = ordering(config);
    assert!(o.update(&world.view(), None, VEHICLE, &victims(), 0).is_some());
    assert_eq!(o.recomputations(), 1);
    assert_eq!(o.legs().len(), 2);
    o
}

#[test]
fn legs_run_from_the_vehicle_through_the_order_in_world_coordinates() {
    let world = World::new();
    let o = started(&world, OrderingConfig::default());
    let order = o.order().unwrap().clone();
    let v = victims();
    let legs = o.legs();
    assert_eq!(legs[0][0], VEHICLE);
    for (k, leg) in legs.iter().enumerate() {
        assert_eq!(*leg.last().unwrap(), v[order.sequence[k]]);
        if k > 0 {
            assert_eq!(leg[0], v[order.sequence[k - 1]]);
        }
        for w in leg.windows(2) {
            let (a, b) = (world.geometry().cell_of(w[0]).unwrap(), world.geometry().cell_of(w[1]).unwrap());
            assert!(a.0.abs_diff(b.0) <= 1 && a.1.abs_diff(b.1) <= 1, "8-connected: {w:?}");
        }
        // Open ground: the leg is about as long as the straight line between its ends.
        let length: f64 = leg.windows(2).map(|w| w[0].distance(w[1])).sum();
        let straight = leg[0].distance(*leg.last().unwrap());
        assert!(length >= straight - 1e-9 && length <= straight * 1.09 + 1.0, "{length} vs {straight}");
    }
}

#[test]
fn new_obstacles_away_from_every_leg_cost_no_matrix() {
    let mut world = World::new();
    let mut o = started(&world, OrderingConfig::default());
    let g = world.geometry();
    let mut now = 0;
    let mut step = |o: &mut Ordering, world: &World, change: MapChange| {
        now += 100_000;
        let out = o.update(&world.view(), Some(&change), VEHICLE, &victims(), now).is_some();
        assert!(!out, "no new order");
        assert_eq!(o.recomputations(), 1, "no matrix for {change:?}");
        assert!(!o.map_recompute_pending());
    };

    // Far from every leg: the window's corner.
    assert!(distance_to_legs(&o, g, (118, 78)) > 10);
    let c = world.occupy(&[(118, 78), (117, 78)]);
    step(&mut o, &world, c);
    // Two cells from a leg: outside the one-cell neighbourhood.
    for k in 0..2 {
        let cell = cell_at_distance(&o, &world, k, 2);
        let c = world.occupy(&[cell]);
        step(&mut o, &world, c);
    }
    // Beside a leg but without new obstacles (cells freed; the bit says none appeared).
    let beside = cell_at_distance(&o, &world, 0, 1);
    let c = world.free(&[beside]);
    step(&mut o, &world, c);
    // The window recentres (the whole window redrawn, bringing an obstacle far away).
    let c = world.recentre(4, -3, true);
    step(&mut o, &world, c);
    let c = world.recentre(-8, 2, false);
    step(&mut o, &world, c);
}

#[test]
fn a_new_obstacle_within_a_cell_of_a_leg_recomputes_once() {
    let mut world = World::new();
    let mut o = started(&world, OrderingConfig::default());
    let beside = cell_at_distance(&o, &world, 1, 1);
    let c = world.occupy(&[beside]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 10 * SECOND);
    assert_eq!(o.recomputations(), 2);
    assert!(!o.map_recompute_pending());
    // Nothing new: no more matrices, whether the map is quiet, the same cells are redrawn,
    // or the window recentres over them.
    o.update(&world.view(), None, VEHICLE, &victims(), 20 * SECOND);
    let redrawn = MapChange { seq: c.seq + 1, ..c };
    o.update(&world.view(), Some(&redrawn), VEHICLE, &victims(), 30 * SECOND);
    let c = world.recentre(10, -6, true);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 40 * SECOND);
    assert_eq!(o.recomputations(), 2);
}

#[test]
fn legs_are_held_in_world_coordinates_across_a_recentred_window() {
    let mut world = World::new();
    let mut o = started(&world, OrderingConfig::default());
    // A cell beside a leg in the first window's indices.
    let old_index = cell_at_distance(&o, &world, 0, 1);
    let c = world.recentre(10, -6, false);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), SECOND);
    assert_eq!(o.recomputations(), 1);
    // The same index in the moved window lies elsewhere on the ground, away from the legs.
    assert!(distance_to_legs(&o, world.geometry(), old_index) >= 2);
    let c = world.occupy(&[old_index]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 2 * SECOND);
    assert_eq!(o.recomputations(), 1);
    // A cell beside a leg on the ground, in the moved window's indices.
    let beside = cell_at_distance(&o, &world, 0, 1);
    let c = world.occupy(&[beside]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 3 * SECOND);
    assert_eq!(o.recomputations(), 2);
}

#[test]
fn a_leg_along_a_wall_is_not_retriggered_by_the_wall() {
    let mut world = World::new();
    // A wall between the vehicle and both victims, known before the first order.
    let wall: Vec<(u32, u32)> = (10..100).map(|x| (x, 40)).collect();
    world.occupy(&wall);
    let mut o = started(&world, OrderingConfig::default());
    let g = world.geometry();
    let hugs = leg_cells(&o, g).iter().any(|c| wall.iter().any(|w| w.0.abs_diff(c.0) <= 1 && w.1.abs_diff(c.1) <= 1));
    assert!(hugs, "a leg runs round the wall's end, beside it");
    // The window recentres with a new obstacle far away: the wall beside the leg is in the
    // changed box and occupied, but not new.
    world.occupy(&[(118, 78)]);
    let c = world.recentre(1, 1, true);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), SECOND);
    assert_eq!(o.recomputations(), 1);
    // Freed and occupied again: new again.
    // A wall cell beside a leg, in the moved window's indices.
    let g = world.geometry();
    let hugged = wall
        .iter()
        .map(|&(x, y)| (x - 1, y - 1))
        .find(|&c| distance_to_legs(&o, g, c) <= 1)
        .expect("a wall cell beside a leg");
    let c = world.free(&[hugged]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 2 * SECOND);
    assert_eq!(o.recomputations(), 1);
    let c = world.occupy(&[hugged]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 3 * SECOND);
    assert_eq!(o.recomputations(), 2);
}

#[test]
fn map_triggered_recomputes_wait_for_min_recompute_s() {
    let mut world = World::new();
    let config = OrderingConfig { min_recompute_s: 2.0, ..Default::default() };
    let mut o = started(&world, config);
    let c = world.occupy(&[cell_at_distance(&o, &world, 0, 1)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 10 * SECOND);
    assert_eq!(o.recomputations(), 2, "the first trigger recomputes at once");

    // A second trigger one second later waits, across quiet updates and further changes.
    let c = world.occupy(&[cell_at_distance(&o, &world, 1, 1)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 11 * SECOND);
    assert_eq!(o.recomputations(), 2);
    assert!(o.map_recompute_pending());
    let c = world.occupy(&[(118, 78)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 11 * SECOND + 500_000);
    o.update(&world.view(), None, VEHICLE, &victims(), 12 * SECOND - 1);
    assert_eq!(o.recomputations(), 2);
    // Done at the first update once the interval has passed, and only once.
    o.update(&world.view(), None, VEHICLE, &victims(), 12 * SECOND);
    assert_eq!(o.recomputations(), 3);
    assert!(!o.map_recompute_pending());
    o.update(&world.view(), None, VEHICLE, &victims(), 20 * SECOND);
    assert_eq!(o.recomputations(), 3);

    // A pending trigger is served by a victim change, which does not wait.
    let c = world.occupy(&[cell_at_distance(&o, &world, 1, 1)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 21 * SECOND);
    assert_eq!(o.recomputations(), 4);
    let c = world.occupy(&[cell_at_distance(&o, &world, 0, 1)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 22 * SECOND);
    assert!(o.map_recompute_pending());
    let mut more = victims();
    more.push(Point2::new(30.25, 20.25));
    o.update(&world.view(), None, VEHICLE, &more, 22 * SECOND);
    assert_eq!(o.recomputations(), 5);
    assert!(!o.map_recompute_pending());
    o.update(&world.view(), None, VEHICLE, &more, 30 * SECOND);
    assert_eq!(o.recomputations(), 5);
}

#[test]
fn victim_changes_recompute_immediately() {
    let mut world = World::new();
    let mut o = started(&world, OrderingConfig::default());
    // A map recompute at 10 s opens the rate-limit interval; victim changes ignore it.
    let c = world.occupy(&[cell_at_distance(&o, &world, 0, 1)]);
    o.update(&world.view(), Some(&c), VEHICLE, &victims(), 10 * SECOND);
    assert_eq!(o.recomputations(), 2);
    let mut v = victims();
    v.push(Point2::new(30.25, 20.25));
    let added = o.update(&world.view(), None, VEHICLE, &v, 10 * SECOND + 1).expect("a new order").clone();
    assert_eq!(added.sequence.len(), 3);
    assert_eq!(o.recomputations(), 3);
    // Refined by less than `victim_moved_m`: nothing.
    v[2].x += 0.5;
    assert!(o.update(&world.view(), None, VEHICLE, &v, 10 * SECOND + 2).is_none());
    assert_eq!(o.recomputations(), 3);
    // Moved by more: at once.
    v[2].x += 2.0;
    assert!(o.update(&world.view(), None, VEHICLE, &v, 10 * SECOND + 3).is_some());
    assert_eq!(o.recomputations(), 4);
    // Reached (removed): at once.
    v.remove(0);
    assert!(o.update(&world.view(), None, VEHICLE, &v, 10 * SECOND + 4).is_some());
    assert_eq!(o.recomputations(), 5);
    assert_eq!(o.victims(), &v[..]);
}

#[test]
fn one_victim_computes_no_matrix() {
    let mut world = World::new();
    let mut o = ordering(OrderingConfig::default());
    let mut v = vec![Point2::new(10.25, 10.25)];
    let order = o.update(&world.view(), None, VEHICLE, &v, 0).expect("an order").clone();
    assert_eq!((order.sequence, order.method), (vec![0], Method::Trivial));
    assert!(order.unreachable.is_empty());
    assert!(o.matrix().is_none() && o.legs().is_empty());
    // Map changes, even obstacles on the straight line and round the victim, and
    // refinements of its position below `victim_moved_m`.
    let g = world.geometry();
    let (vx, vy) = g.cell_of(v[0]).unwrap();
    let around: Vec<(u32, u32)> =
        (vx - 1..=vx + 1).flat_map(|x| (vy - 1..=vy + 1).map(move |y| (x, y))).filter(|&c| c != (vx, vy)).collect();
    for k in 0..3u64 {
        let c = match k {
            0 => world.occupy(&[(40, 45), (30, 30)]),
            1 => world.occupy(&around),
            _ => world.recentre(3, 3, true),
        };
        v[0].y += 0.3;
        assert!(o.update(&world.view(), Some(&c), VEHICLE, &v, (k + 1) * 10 * SECOND).is_none());
        assert!(!o.map_recompute_pending());
    }
    assert_eq!(o.recomputations(), 0);
    // Moved further: a new order, still no matrix.
    v[0].x += 5.0;
    assert!(o.update(&world.view(), None, VEHICLE, &v, 50 * SECOND).is_some());
    assert_eq!(o.recomputations(), 0);
    // A second victim: now there is something to order.
    v.push(Point2::new(50.25, 10.25));
    o.update(&world.view(), None, VEHICLE, &v, 51 * SECOND);
    assert_eq!(o.recomputations(), 1);
    // Back to one: none again.
    v.pop();
    o.update(&world.view(), None, VEHICLE, &v, 52 * SECOND);
    assert_eq!(o.recomputations(), 1);
    assert!(o.legs().is_empty());
}

#[test]
fn a_map_recompute_keeps_an_order_that_is_not_beaten_by_the_tolerance() {
    let mut world = World::new();
    let mut o = started(&world, OrderingConfig::default());
    let before = o.order().unwrap().sequence.clone();
    // A new obstacle beside a leg that barely lengthens it: a matrix, the same order.
    let c = world.occupy(&[cell_at_distance(&o, &world, 1, 1)]);
    assert!(o.update(&world.view(), Some(&c), VEHICLE, &victims(), 10 * SECOND).is_none());
    assert_eq!(o.recomputations(), 2);
    assert_eq!(o.order().unwrap().sequence, before);
}

#[test]
fn an_unreachable_victim_is_looked_at_again_when_the_map_changes() {
    let mut world = World::new();
    let v = victims();
    let g = world.geometry();
    let (vx, vy) = g.cell_of(v[0]).unwrap();
    let ring: Vec<(u32, u32)> = (vx - 2..=vx + 2)
        .flat_map(|x| (vy - 2..=vy + 2).map(move |y| (x, y)))
        .filter(|&(x, y)| x.abs_diff(vx) == 2 || y.abs_diff(vy) == 2)
        .collect();
    world.occupy(&ring);
    let mut o = ordering(OrderingConfig::default());
    let first = o.update(&world.view(), None, VEHICLE, &v, 0).unwrap().clone();
    assert_eq!((first.sequence, first.unreachable), (vec![1], vec![0]));
    // The ring opens (cells freed, no new obstacle): the victim re-enters the order.
    let c = world.free(&ring[..3]);
    let again = o.update(&world.view(), Some(&c), VEHICLE, &v, SECOND).expect("reachable again").clone();
    assert_eq!(o.recomputations(), 2);
    assert!(again.unreachable.is_empty() && again.sequence.len() == 2);
}
