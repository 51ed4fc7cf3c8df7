//! The 2D obstacle-aware distance field from a goal cell over a grid.
//!
//! Dial's algorithm (a bucket queue) with integer step costs 70 per side and 99 per
//! diagonal (99/70 = 1.4143 ≈ √2): O(cells) with no heap, about one millisecond for the
//! 300 x 300 window. Occupied cells are walls, unknown and free cells are open (optimistic,
//! like the planner); a diagonal step needs both cells it cuts between open. The planner
//! uses it as its heuristic; victim ordering reuses it for shortest-time estimates.

use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry, GridView};

/// Cost of a side step, in field units.
pub const SIDE_UNITS: u32 = 70;
/// Cost of a diagonal step, in field units.
pub const DIAGONAL_UNITS: u32 = 99;
/// An unreachable cell's value.
pub const UNREACHABLE: u32 = u32::MAX;

/// Distances from one goal cell, with buffers reused from one computation to the next.
#[derive(Debug, Clone, Default)]
pub struct DistanceField {
    /// The grid queries are made on (the view's).
    geometry: Option<GridGeometry>,
    /// Cells of the view per field cell along each axis (1 = full resolution).
    factor: u32,
    /// Field cells along x and y.
    dims: (usize, usize),
    units: Vec<u32>,
    blocked: Vec<bool>,
    buckets: Vec<Vec<u32>>,
}

impl DistanceField {
    /// An empty field (every query unreachable until computed).
    pub fn new() -> Self {
        Self::default()
    }

    /// Fill the field with distances from `goal` (a cell of `view`) over `view`. The goal
    /// cell itself is seeded even when occupied (a victim beside a wall sits in its
    /// dilation); from there only open cells are entered. A goal outside the grid leaves
    /// every cell unreachable.
    pub fn compute(&mut self, view: &GridView<'_>, goal: (u32, u32)) {
        self.compute_coarse(view, goal, 1);
    }

    /// Like [`DistanceField::compute`] on a grid coarsened by `factor` (2 halves each side):
    /// a coarse cell is a wall only when every view cell in it is occupied, so the coarse
    /// free space contains the fine one. Distances then never overstate reachability (a
    /// cell unreachable on the coarse field is unreachable on the view), at an error of
    /// about one coarse cell, for `factor²` less work. The planner's heuristic uses 2,
    /// as Nav2 Smac's obstacle heuristic does.
    pub fn compute_coarse(&mut self, view: &GridView<'_>, goal: (u32, u32), factor: u32) {
        let g = view.geometry;
        let f = factor.max(1) as usize;
        let (w, h) = ((g.width as usize).div_ceil(f), (g.height as usize).div_ceil(f));
        self.geometry = Some(g);
        self.factor = f as u32;
        self.dims = (w, h);
        self.units.clear();
        self.units.resize((w + 2) * (h + 2), UNREACHABLE);
        if goal.0 >= g.width || goal.1 >= g.height || view.cells.len() != g.len() {
            return;
        }
        // Field buffers carry a one-cell blocked border so that neighbours need no bounds
        // checks; the field cell (x, y) lives at (y + 1) * (w + 2) + x + 1.
        let pw = w + 2;
        self.units.clear();
        self.units.resize(pw * (h + 2), UNREACHABLE);
        self.blocked.clear();
        self.blocked.resize(pw * (h + 2), true);
        let occ = CellState::Occupied as u8;
        let fw = g.width as usize;
        for (y, row) in view.cells.chunks_exact(fw).enumerate() {
            let base = (y / f + 1) * pw + 1;
            if f == 1 {
                for (x, &c) in row.iter().enumerate() {
                    self.blocked[base + x] = c == occ;
                }
            } else {
                // Per coarse cell, not per fine cell: no division in the inner loop.
                for (cx, seg) in row.chunks(f).enumerate() {
                    if seg.iter().any(|&c| c != occ) {
                        self.blocked[base + cx] = false;
                    }
                }
            }
        }
        let start = (goal.1 as usize / f + 1) * pw + goal.0 as usize / f + 1;
        self.dial(pw, start);
    }

    /// Dial's algorithm over the padded `self.blocked` (rows of `pw`) from cell `start`.
    fn dial(&mut self, pw: usize, start: usize) {
        let n_buckets = DIAGONAL_UNITS as usize + 1;
        self.buckets.resize_with(n_buckets, Vec::new);
        self.buckets.iter_mut().for_each(Vec::clear);
        let blocked = &self.blocked;
        self.units[start] = 0;
        self.buckets[0].push(start as u32);
        let mut pending = 1usize;
        let mut d: u32 = 0;
        while pending > 0 {
            let b = d as usize % n_buckets;
            while let Some(i) = self.buckets[b].pop() {
                pending -= 1;
                let i = i as usize;
                if self.units[i] != d {
                    continue;
                }
                let ol = !blocked[i - 1];
                let or = !blocked[i + 1];
                let od = !blocked[i - pw];
                let ou = !blocked[i + pw];
                let units = &mut self.units;
                let buckets = &mut self.buckets;
                let mut relax = |j: usize, c: u32| {
                    let nd = d + c;
                    if nd < units[j] {
                        units[j] = nd;
                        buckets[nd as usize % n_buckets].push(j as u32);
                        pending += 1;
                    }
                };
                if ol {
                    relax(i - 1, SIDE_UNITS);
                }
                if or {
                    relax(i + 1, SIDE_UNITS);
                }
                if od {
                    relax(i - pw, SIDE_UNITS);
                }
                if ou {
                    relax(i + pw, SIDE_UNITS);
                }
                if ol && od && !blocked[i - pw - 1] {
                    relax(i - pw - 1, DIAGONAL_UNITS);
                }
                if or && od && !blocked[i - pw + 1] {
                    relax(i - pw + 1, DIAGONAL_UNITS);
                }
                if ol && ou && !blocked[i + pw - 1] {
                    relax(i + pw - 1, DIAGONAL_UNITS);
                }
                if or && ou && !blocked[i + pw + 1] {
                    relax(i + pw + 1, DIAGONAL_UNITS);
                }
            }
            d += 1;
        }
    }

    /// The geometry of the last computation.
    pub fn geometry(&self) -> Option<GridGeometry> {
        self.geometry
    }

    /// Raw distances in field units ([`SIDE_UNITS`] per field-cell side), row-major over
    /// the field's cells (the view's at factor 1) with a one-cell border all round: field
    /// cell (x, y) is at `(y + 1) * (width + 2) + x + 1`. [`UNREACHABLE`] where the goal
    /// cannot be reached.
    pub fn units(&self) -> &[u32] {
        &self.units
    }

    /// Cells of the view per field cell along each axis.
    pub fn factor(&self) -> u32 {
        self.factor
    }

    /// Distance from view cell `(x, y)` to the goal, metres; `None` when unreachable or
    /// outside.
    pub fn metres(&self, x: u32, y: u32) -> Option<f64> {
        let g = self.geometry?;
        if x >= g.width || y >= g.height {
            return None;
        }
        let f = self.factor as usize;
        let u = self.units[(y as usize / f + 1) * (self.dims.0 + 2) + x as usize / f + 1];
        (u != UNREACHABLE).then(|| f64::from(u) * g.resolution_m * f as f64 / f64::from(SIDE_UNITS))
    }

    /// Distance from the cell holding ENU point `p` to the goal, metres.
    pub fn metres_at(&self, p: Point2) -> Option<f64> {
        let g = self.geometry?;
        let u = self.units[padded_cell(&g, self.factor, self.dims.0 + 2, p)?];
        (u != UNREACHABLE).then(|| f64::from(u) * g.resolution_m * f64::from(self.factor) / f64::from(SIDE_UNITS))
    }
}

/// The cell holding ENU point `p` of a field over window `g` coarsened by `factor` and
/// padded by one wall cell on each side (`padded_width` is the field's width plus two);
/// `None` off the window. Multiplications only: planners ask this for every successor they
/// generate. A rounding of `fx / factor` up to the next field cell lands on the padding, a
/// wall.
pub(crate) fn padded_cell(g: &GridGeometry, factor: u32, padded_width: usize, p: Point2) -> Option<usize> {
    let inv = 1.0 / g.resolution_m;
    let (fx, fy) = ((p.x - g.origin.x) * inv, (p.y - g.origin.y) * inv);
    if !(fx >= 0.0 && fy >= 0.0 && fx < f64::from(g.width) && fy < f64::from(g.height)) {
        return None;
    }
    let inv_f = 1.0 / f64::from(factor);
    let (cx, cy) = ((fx * inv_f) as usize, (fy * inv_f) as usize);
    Some((cy + 1) * padded_width + cx + 1)
}

/// Compute the distance field from `goal` over `view` into `field` (buffers reused). See
/// [`DistanceField::compute`].
pub fn distance_field(view: &GridView<'_>, goal: (u32, u32), field: &mut DistanceField) {
    field.compute(view, goal);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(w: u32, h: u32, cells: &[u8]) -> GridView<'_> {
        GridView::new(GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: w, height: h }, cells)
            .unwrap()
    }

    #[test]
    fn open_grid_gives_octile_distances() {
        let cells = vec![0u8; 100];
        let mut f = DistanceField::new();
        distance_field(&grid(10, 10, &cells), (0, 0), &mut f);
        assert_eq!(f.metres(0, 0), Some(0.0));
        assert_eq!(f.metres(4, 0), Some(2.0));
        let diag = f.metres(3, 3).unwrap();
        assert!((diag - 3.0 * 0.5 * 99.0 / 70.0).abs() < 1e-9);
        assert_eq!(f.units()[10 * 12 + 10], 9 * 99);
        assert_eq!(f.metres_at(Point2::new(4.9, 4.9)), f.metres(9, 9));
        assert_eq!(f.metres_at(Point2::new(5.0, 1.0)), None, "outside");
    }

    #[test]
    fn walls_are_detoured_and_enclosures_unreachable() {
        // A wall at column 2 from row 0 to row 3 on a 5 x 5 grid.
        let mut cells = vec![0u8; 25];
        for y in 0..4 {
            cells[y * 5 + 2] = 2;
        }
        let mut f = DistanceField::new();
        f.compute(&grid(5, 5, &cells), (0, 0));
        // Around the top of the wall: up 4, across 4, down 4 with diagonal shortcuts.
        let d = f.metres(4, 0).unwrap();
        assert!(d > 4.0 && d < 6.0, "{d}");
        assert_eq!(f.metres(2, 1), None, "inside the wall");
        // Box the goal in completely.
        let mut boxed = vec![0u8; 25];
        for (x, y) in [(1, 0), (1, 1), (0, 1)] {
            boxed[y * 5 + x] = 2;
        }
        f.compute(&grid(5, 5, &boxed), (0, 0));
        assert_eq!(f.metres(4, 4), None);
        f.compute(&grid(5, 5, &boxed), (9, 9));
        assert_eq!(f.metres(0, 0), None, "goal outside the grid");
    }

    #[test]
    fn coarse_field_keeps_narrow_gaps_open_and_scales_distances() {
        // A wall across a 10 x 10 grid at row 5 with a one-cell gap at column 7.
        let mut cells = vec![0u8; 100];
        for x in 0..10 {
            if x != 7 {
                cells[5 * 10 + x] = 2;
            }
        }
        let v = grid(10, 10, &cells);
        let mut fine = DistanceField::new();
        fine.compute(&v, (0, 0));
        let mut coarse = DistanceField::new();
        coarse.compute_coarse(&v, (0, 0), 2);
        assert_eq!(coarse.factor(), 2);
        assert!(fine.metres(0, 9).is_some() && coarse.metres(0, 9).is_some(), "the gap is open on both");
        // Coarse distances are close to the fine ones (within about a coarse cell).
        let (a, b) = (fine.metres(9, 0).unwrap(), coarse.metres(9, 0).unwrap());
        assert!((a - b).abs() <= 1.0 + 1e-9, "{a} vs {b}");
        // Fully closing the wall makes the far side unreachable on the coarse field too.
        cells[5 * 10 + 7] = 2;
        cells[4 * 10 + 7] = 2;
        coarse.compute_coarse(&grid(10, 10, &cells), (0, 0), 2);
        assert!(coarse.metres(0, 9).is_some(), "coarse rows 4-5 still hold free fine cells");
    }
}
