//! A 2D Dijkstra travel-time field over the occupancy grid.
//!
//! Costs are seconds at the vehicle's top speed over 8-connected cell centres (orthogonal
//! step = resolution, diagonal = resolution·√2). Unknown cells are traversable (the
//! planner is optimistic too), occupied cells are blocked, and a diagonal step may not cut
//! the corner of an occupied cell (the vehicle cannot squeeze between two diagonal
//! obstacles). The field ignores the vehicle's footprint and heading: it ranks victims, the
//! planner finds the drivable path.
//!
//! The world outside the grid window reads as unknown, so a point outside is reached
//! through the window's boundary cells plus a straight line (and a source outside seeds the
//! boundary cells the same way). Paths that leave the window and come back in are not
//! modelled.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glide_messages::grid::{CellState, GridGeometry, GridView};
use glide_messages::Point2;

/// Travel time of a cell nobody reached.
pub const UNREACHED: f64 = f64::INFINITY;

/// Where the shortest path to a point leaves the field's cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Arrival {
    /// Nowhere: the point is unreachable.
    Unreached,
    /// It does not touch the grid: a straight line from a source outside the window.
    Direct,
    /// At this cell, then on to the point (its own cell, a neighbour of an occupied one,
    /// or a boundary cell for a point outside).
    Cell(u32, u32),
}

/// Eight neighbours: (dx, dy, diagonal).
const NEIGHBOURS: [(i32, i32, bool); 8] = [
    (1, 0, false),
    (-1, 0, false),
    (0, 1, false),
    (0, -1, false),
    (1, 1, true),
    (1, -1, true),
    (-1, 1, true),
    (-1, -1, true),
];

/// Travel times from one source to every cell of a grid. Reuse one field for many sources:
/// its buffers are allocated once per grid size.
#[derive(Debug, Clone)]
pub struct DistanceField {
    geometry: GridGeometry,
    speed_mps: f64,
    source: Point2,
    source_inside: bool,
    time_s: Vec<f64>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

impl Default for DistanceField {
    fn default() -> Self {
        Self::new()
    }
}

impl DistanceField {
    /// An empty field (no grid yet).
    pub fn new() -> Self {
        Self {
            geometry: GridGeometry { origin: Point2::default(), resolution_m: 1.0, width: 0, height: 0 },
            speed_mps: 1.0,
            source: Point2::default(),
            source_inside: false,
            time_s: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    /// Compute travel times from `source` over `grid` at `speed_mps`. The source cell
    /// counts as traversable even when occupied (a victim lying against a wall is still
    /// somewhere to drive to). A non-finite source or a non-positive speed leaves every cell
    /// unreached.
    pub fn compute(&mut self, grid: &GridView<'_>, source: Point2, speed_mps: f64) {
        let g = grid.geometry;
        self.geometry = g;
        self.speed_mps = speed_mps;
        self.source = source;
        self.time_s.clear();
        self.time_s.resize(g.len(), UNREACHED);
        self.heap.clear();
        self.source_inside = false;
        if g.is_empty() || !source.is_finite() || !(speed_mps.is_finite() && speed_mps > 0.0) {
            return;
        }
        match g.cell_of(source) {
            Some((x, y)) => {
                self.source_inside = true;
                let i = g.index(x, y);
                self.time_s[i] = 0.0;
                self.heap.push(Reverse((0f64.to_bits(), i as u32)));
            }
            None => {
                // Outside the window: enter through any free boundary cell, straight line.
                for (x, y) in perimeter(g) {
                    let i = g.index(x, y);
                    if grid.state(x, y) == CellState::Occupied {
                        continue;
                    }
                    let t = source.distance(g.center_of(x, y)) / speed_mps;
                    if t < self.time_s[i] {
                        self.time_s[i] = t;
                        self.heap.push(Reverse((t.to_bits(), i as u32)));
                    }
                }
            }
        }
        self.run(grid);
    }

    fn run(&mut self, grid: &GridView<'_>) {
        let g = self.geometry;
        let (w, h) = (g.width as i32, g.height as i32);
        let step = g.resolution_m / self.speed_mps;
        let diag = step * std::f64::consts::SQRT_2;
        let blocked = |x: i32, y: i32| grid.cells[y as usize * w as usize + x as usize] >= CellState::Occupied as u8;
        // Non-negative finite f64 order like their bit patterns, so the heap key is exact.
        while let Some(Reverse((bits, i))) = self.heap.pop() {
            let t = f64::from_bits(bits);
            let i = i as usize;
            if t > self.time_s[i] {
                continue;
            }
            let (x, y) = ((i % w as usize) as i32, (i / w as usize) as i32);
            for (dx, dy, diagonal) in NEIGHBOURS {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h || blocked(nx, ny) {
                    continue;
                }
                if diagonal && (blocked(x + dx, y) || blocked(x, y + dy)) {
                    continue;
                }
                let n = ny as usize * w as usize + nx as usize;
                let nt = t + if diagonal { diag } else { step };
                if nt < self.time_s[n] {
                    self.time_s[n] = nt;
                    self.heap.push(Reverse((nt.to_bits(), n as u32)));
                }
            }
        }
    }

    /// The grid the field was computed on.
    pub fn geometry(&self) -> GridGeometry {
        self.geometry
    }

    /// Travel time to cell `(x, y)`, seconds ([`UNREACHED`] when unreachable or outside).
    pub fn cell_time_s(&self, x: u32, y: u32) -> f64 {
        if x < self.geometry.width && y < self.geometry.height {
            self.time_s[self.geometry.index(x, y)]
        } else {
            UNREACHED
        }
    }

    /// Travel time from the source to point `p`, seconds, or [`UNREACHED`].
    ///
    /// Inside the grid: the time of `p`'s cell; when that cell is occupied (a victim
    /// against an obstacle), the best neighbour plus one step. Outside: the best boundary
    /// cell plus the straight line, or the straight line from an outside source when it
    /// does not cross the window.
    pub fn time_to(&self, p: Point2) -> f64 {
        self.arrival(p).0
    }

    /// The time to `p` and where its shortest path leaves the grid's cells (see
    /// [`DistanceField::time_to`]).
    fn arrival(&self, p: Point2) -> (f64, Arrival) {
        let g = self.geometry;
        if !p.is_finite() || g.is_empty() || self.time_s.len() != g.len() {
            return (UNREACHED, Arrival::Unreached);
        }
        if let Some((x, y)) = g.cell_of(p) {
            let own = self.cell_time_s(x, y);
            if own.is_finite() {
                return (own, Arrival::Cell(x, y));
            }
            let step = g.resolution_m / self.speed_mps;
            let mut best = (UNREACHED, Arrival::Unreached);
            for (dx, dy, diagonal) in NEIGHBOURS {
                let (nx, ny) = (x as i64 + dx as i64, y as i64 + dy as i64);
                if nx < 0 || ny < 0 {
                    continue;
                }
                let (nx, ny) = (nx as u32, ny as u32);
                let t = self.cell_time_s(nx, ny) + if diagonal { step * std::f64::consts::SQRT_2 } else { step };
                if t < best.0 {
                    best = (t, Arrival::Cell(nx, ny));
                }
            }
            return best;
        }
        let mut best = (UNREACHED, Arrival::Unreached);
        if self.source.is_finite() && !self.source_inside && !segment_crosses(g, self.source, p) {
            best = (self.source.distance(p) / self.speed_mps, Arrival::Direct);
        }
        for (x, y) in perimeter(g) {
            let t = self.cell_time_s(x, y);
            if t.is_finite() {
                let t = t + g.center_of(x, y).distance(p) / self.speed_mps;
                if t < best.0 {
                    best = (t, Arrival::Cell(x, y));
                }
            }
        }
        best
    }

    /// The shortest path from the source to `p` in ENU coordinates, written into `out`
    /// (cleared first): the source, the centres of the cells the path crosses, then `p`.
    /// Outside the window the path runs straight (to or from a boundary cell, or directly
    /// between two outside points), as [`DistanceField::time_to`] costs it. Consecutive
    /// cell centres are 8-neighbours. Returns false, leaving `out` empty, when `p` is
    /// unreachable or `grid` is not the grid the field was computed on.
    ///
    /// The path is read back from the field by descent: from `p`'s cell, repeatedly step to
    /// a neighbour whose time plus the step's cost gives this cell's time (a Dijkstra
    /// predecessor), over the same moves the field allows. That costs a few neighbour reads
    /// per cell of the path and nothing during [`DistanceField::compute`].
    pub fn path_to(&self, grid: &GridView<'_>, p: Point2, out: &mut Vec<Point2>) -> bool {
        out.clear();
        if grid.geometry != self.geometry || grid.cells.len() != self.time_s.len() {
            return false;
        }
        let (t, arrival) = self.arrival(p);
        if !t.is_finite() {
            return false;
        }
        let start = match arrival {
            Arrival::Unreached => return false,
            Arrival::Direct => {
                out.extend([self.source, p]);
                return true;
            }
            Arrival::Cell(x, y) => (x, y),
        };
        out.push(p);
        self.descend(grid, start, out);
        out.push(self.source);
        out.reverse();
        true
    }

    /// Push the centres of the cells from `start` back to a cell the source seeded
    /// directly (its own cell, or a boundary cell for a source outside), `start` first.
    fn descend(&self, grid: &GridView<'_>, start: (u32, u32), out: &mut Vec<Point2>) {
        let g = self.geometry;
        let (w, h) = (g.width as i64, g.height as i64);
        let step = g.resolution_m / self.speed_mps;
        let diag = step * std::f64::consts::SQRT_2;
        let blocked = |x: i64, y: i64| grid.cells[y as usize * w as usize + x as usize] >= CellState::Occupied as u8;
        let (mut x, mut y) = (i64::from(start.0), i64::from(start.1));
        // Each step lowers the time by at least one cell's cost, so this bound is never
        // reached; it only guards against a field that does not match the grid.
        for _ in 0..g.len() {
            out.push(g.center_of(x as u32, y as u32));
            let here = self.time_s[g.index(x as u32, y as u32)];
            let mut best: Option<(f64, i64, i64)> = None;
            for (dx, dy, diagonal) in NEIGHBOURS {
                let (nx, ny) = (x + i64::from(dx), y + i64::from(dy));
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                // The same corner rule as the field's expansion (the two cells it checks are
                // the same from either end of the step).
                if diagonal && (blocked(nx, y) || blocked(x, ny)) {
                    continue;
                }
                let t = self.time_s[g.index(nx as u32, ny as u32)] + if diagonal { diag } else { step };
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, nx, ny));
                }
            }
            // The predecessor reproduces this cell's time exactly (the field computed it by
            // the same sum); the tolerance only absorbs rounding differences.
            match best {
                Some((t, nx, ny)) if t <= here + 1e-9 * here.max(1.0) => (x, y) = (nx, ny),
                _ => return,
            }
        }
    }
}

/// The boundary cells of a grid, each once.
fn perimeter(g: GridGeometry) -> impl Iterator<Item = (u32, u32)> {
    let (w, h) = (g.width, g.height);
    let bottom_top = (0..w).flat_map(move |x| {
        let top = (h > 1).then_some((x, h - 1));
        std::iter::once((x, 0)).chain(top)
    });
    let sides = (1..h.saturating_sub(1)).flat_map(move |y| {
        let right = (w > 1).then_some((w - 1, y));
        std::iter::once((0, y)).chain(right)
    });
    bottom_top.chain(sides).filter(move |_| w > 0 && h > 0)
}

/// Whether segment `a`–`b` passes through the grid's rectangle (Liang–Barsky clipping).
fn segment_crosses(g: GridGeometry, a: Point2, b: Point2) -> bool {
    let (x0, y0) = (g.origin.x, g.origin.y);
    let (x1, y1) = (x0 + f64::from(g.width) * g.resolution_m, y0 + f64::from(g.height) * g.resolution_m);
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.x - x0), (dx, x1 - a.x), (-dy, a.y - y0), (dy, y1 - a.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(w: u32, h: u32) -> GridGeometry {
        GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 1.0, width: w, height: h }
    }

    #[test]
    fn open_grid_gives_octile_distance() {
        let g = geometry(20, 20);
        let cells = vec![0u8; g.len()];
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(0.5, 0.5), 2.0);
        // 10 east, 4 north: 4 diagonals + 6 straight, at 2 m/s.
        let expected = (4.0 * std::f64::consts::SQRT_2 + 6.0) / 2.0;
        assert!((f.time_to(Point2::new(10.5, 4.5)) - expected).abs() < 1e-9);
        assert_eq!(f.cell_time_s(0, 0), 0.0);
    }

    #[test]
    fn a_wall_forces_a_detour_and_a_closed_box_is_unreachable() {
        let g = geometry(11, 11);
        let mut cells = vec![1u8; g.len()];
        // Wall at x = 5 from y = 0 to y = 9; the gap is at y = 10.
        for y in 0..10 {
            cells[g.index(5, y)] = 2;
        }
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(0.5, 0.5), 1.0);
        let around = f.time_to(Point2::new(10.5, 0.5));
        assert!(around > 19.0, "must go round the wall, got {around}");
        assert!(around.is_finite());

        // Box the target in completely.
        let mut boxed = vec![1u8; g.len()];
        for (x, y) in [(7, 7), (8, 7), (9, 7), (7, 8), (9, 8), (7, 9), (8, 9), (9, 9)] {
            boxed[g.index(x, y)] = 2;
        }
        let view = GridView::new(g, &boxed).unwrap();
        f.compute(&view, Point2::new(0.5, 0.5), 1.0);
        assert_eq!(f.time_to(Point2::new(8.5, 8.5)), UNREACHED);
    }

    #[test]
    fn diagonal_gaps_are_not_squeezed_through() {
        let g = geometry(2, 2);
        let cells = [1, 2, 2, 1];
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(0.5, 0.5), 1.0);
        assert_eq!(f.cell_time_s(1, 1), UNREACHED);
    }

    #[test]
    fn occupied_target_cell_is_reached_from_its_neighbour() {
        let g = geometry(5, 1);
        let cells = [1, 1, 1, 2, 2];
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(0.5, 0.5), 1.0);
        assert_eq!(f.time_to(Point2::new(3.5, 0.5)), 3.0);
        assert_eq!(f.time_to(Point2::new(4.5, 0.5)), UNREACHED);
    }

    #[test]
    fn points_outside_the_window_go_through_the_boundary() {
        let g = geometry(10, 10);
        let cells = vec![0u8; g.len()];
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(5.5, 5.5), 1.0);
        let t = f.time_to(Point2::new(30.5, 5.5));
        // 4 cells to the boundary cell centre (9.5) then 21 m straight.
        assert!((t - 25.0).abs() < 1e-9, "{t}");

        // Source outside: a point outside on the same side is reached directly.
        f.compute(&view, Point2::new(30.0, 0.0), 1.0);
        assert!((f.time_to(Point2::new(30.0, 20.0)) - 20.0).abs() < 1e-9);
        // Across the window: through its cells, never cheaper than the straight line.
        let across = f.time_to(Point2::new(-10.0, 5.0));
        assert!(across.is_finite() && across >= Point2::new(30.0, 0.0).distance(Point2::new(-10.0, 5.0)) - 1e-9);
    }

    /// The cost of `path` through the cells (the centres after the source, up to the last
    /// centre), checking that every step is one the field allows.
    fn cell_cost(view: &GridView<'_>, path: &[Point2], speed: f64) -> f64 {
        let g = view.geometry;
        let cells: Vec<(u32, u32)> = path.iter().filter_map(|p| g.cell_of(*p)).collect();
        let mut cost = 0.0;
        for w in cells.windows(2) {
            let ((x0, y0), (x1, y1)) = (w[0], w[1]);
            let (dx, dy) = (x1 as i64 - x0 as i64, y1 as i64 - y0 as i64);
            if (dx, dy) == (0, 0) {
                continue;
            }
            assert!(dx.abs() <= 1 && dy.abs() <= 1, "steps are to a neighbour: {:?}", w);
            assert_ne!(view.state(x1, y1), CellState::Occupied, "through an obstacle at {:?}", w[1]);
            if dx != 0 && dy != 0 {
                let corner = view.state(x1, y0) == CellState::Occupied || view.state(x0, y1) == CellState::Occupied;
                assert!(!corner, "cuts a corner: {:?}", w);
                cost += g.resolution_m * std::f64::consts::SQRT_2 / speed;
            } else {
                cost += g.resolution_m / speed;
            }
        }
        cost
    }

    #[test]
    fn paths_follow_the_field_around_walls_and_cost_its_time() {
        use rand::{Rng, SeedableRng};
        let g = geometry(24, 18);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut f = DistanceField::new();
        let mut path = Vec::new();
        let mut found = 0;
        for _ in 0..200 {
            let cells: Vec<u8> =
                (0..g.len()).map(|_| if rng.gen_bool(0.3) { 2 } else { rng.gen_range(0..2) }).collect();
            let view = GridView::new(g, &cells).unwrap();
            let source = Point2::new(rng.gen_range(0.0..24.0), rng.gen_range(0.0..18.0));
            let target = Point2::new(rng.gen_range(0.0..24.0), rng.gen_range(0.0..18.0));
            f.compute(&view, source, 2.0);
            let t = f.time_to(target);
            assert_eq!(f.path_to(&view, target, &mut path), t.is_finite());
            if !t.is_finite() {
                assert!(path.is_empty());
                continue;
            }
            found += 1;
            assert_eq!((path[0], *path.last().unwrap()), (source, target));
            // A target cell the field did not reach (occupied, or walled in) is entered from
            // its best neighbour at one step's cost, as `time_to` counts it.
            let (tx, ty) = g.cell_of(target).unwrap();
            let entered = !f.cell_time_s(tx, ty).is_finite();
            let inner = if entered { &path[..path.len() - 1] } else { &path[..] };
            let mut cost = cell_cost(&view, inner, 2.0);
            if entered {
                let (a, b) = (g.cell_of(inner[inner.len() - 1]).unwrap(), g.cell_of(target).unwrap());
                let diagonal = a.0 != b.0 && a.1 != b.1;
                cost += if diagonal { std::f64::consts::SQRT_2 } else { 1.0 } / 2.0;
            }
            assert!((cost - t).abs() < 1e-9, "path costs {cost}, field says {t}");
        }
        assert!(found > 50, "only {found} reachable cases");
    }

    #[test]
    fn paths_to_and_from_outside_run_straight_beyond_the_window() {
        let g = geometry(10, 10);
        let mut cells = vec![0u8; g.len()];
        for y in 0..9 {
            cells[g.index(5, y)] = 2;
        }
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        let mut path = Vec::new();
        // Inside to outside: through the cells to a boundary cell, then straight.
        f.compute(&view, Point2::new(6.5, 1.5), 1.0);
        let out = Point2::new(-20.5, 1.5);
        assert!(f.path_to(&view, out, &mut path));
        let exit = path[path.len() - 2];
        let (ex, ey) = g.cell_of(exit).unwrap();
        assert!(ex == 0 || ey == 0 || ex == 9 || ey == 9, "leaves through a boundary cell: {exit:?}");
        let cost = cell_cost(&view, &path[..path.len() - 1], 1.0) + exit.distance(out);
        assert!((cost - f.time_to(out)).abs() < 1e-9);
        // Outside to outside without crossing: the straight line.
        f.compute(&view, Point2::new(-5.0, 0.0), 1.0);
        assert!(f.path_to(&view, Point2::new(-5.0, 30.0), &mut path));
        assert_eq!(path, vec![Point2::new(-5.0, 0.0), Point2::new(-5.0, 30.0)]);
        // Outside into the window: from a boundary cell the source seeded.
        assert!(f.path_to(&view, Point2::new(8.5, 2.5), &mut path));
        let entry = path[1];
        let cost = Point2::new(-5.0, 0.0).distance(entry) + cell_cost(&view, &path[1..], 1.0);
        assert!((cost - f.time_to(Point2::new(8.5, 2.5))).abs() < 1e-9);
        // Another grid than the field's: no path.
        let other = GridView::new(geometry(10, 10), &cells[..]).unwrap();
        let moved = GridView { geometry: GridGeometry { origin: Point2::new(1.0, 0.0), ..other.geometry }, ..other };
        assert!(!f.path_to(&moved, Point2::new(8.5, 2.5), &mut path) && path.is_empty());
    }

    #[test]
    fn perimeter_lists_each_boundary_cell_once() {
        let mut cells: Vec<(u32, u32)> = perimeter(geometry(4, 3)).collect();
        cells.sort_unstable();
        cells.dedup();
        assert_eq!(cells.len(), 10);
        assert_eq!(perimeter(geometry(1, 1)).count(), 1);
        assert_eq!(perimeter(geometry(0, 0)).count(), 0);
    }

    #[test]
    fn invalid_inputs_leave_everything_unreached() {
        let g = geometry(3, 3);
        let cells = vec![0u8; g.len()];
        let view = GridView::new(g, &cells).unwrap();
        let mut f = DistanceField::new();
        f.compute(&view, Point2::new(f64::NAN, 0.0), 1.0);
        assert_eq!(f.time_to(Point2::new(1.5, 1.5)), UNREACHED);
        f.compute(&view, Point2::new(0.5, 0.5), 0.0);
        assert_eq!(f.time_to(Point2::new(1.5, 1.5)), UNREACHED);
        assert_eq!(f.time_to(Point2::new(f64::INFINITY, 1.5)), UNREACHED);
    }
}
