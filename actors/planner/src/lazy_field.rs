//! The combined heuristic's distance field, grown only as far as the search asks.
//!
//! The same graph, costs and values as [`DistanceField::compute_coarse`] (8-connected
//! field cells, [`SIDE_UNITS`] per side and [`DIAGONAL_UNITS`] per diagonal, a diagonal
//! needs both cells it cuts between open, a coarse cell is a wall only when every view cell
//! in it is occupied, the goal seeded even when it is a wall), but computed by a backward
//! A* from the goal toward the start that is resumed whenever the planner asks for a cell
//! it has not settled yet (Silver's Reverse Resumable A*, the "true distance heuristic" of
//! hierarchical cooperative A*). The backward search's own heuristic is the octile
//! distance to the start cell, which is consistent, so every cell it closes holds its exact
//! shortest distance: the values are those of the full field, and only the cells whose
//! distance plus octile distance to the start does not exceed that of the cells asked for
//! are settled, a band around the 2D shortest route instead of the whole window. Which view
//! cells are walls is read on first touch, so the untouched part of the window costs
//! nothing either.
//!
//! The open list is a circular bucket queue over the integer `f = g + h` (monotone with a
//! consistent `h`, and a step raises it by at most two diagonals), every buffer is kept
//! across plans, and a plan resets them with two `memset`s.

use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry, GridView};

use crate::distance_field::padded_cell;
#[cfg(doc)]
use crate::DistanceField;
use crate::{DIAGONAL_UNITS, SIDE_UNITS, UNREACHABLE};

// A cell's word: its distance in the low 32 bits, these flags above.
/// The wall status of the cell has been read.
const CLASSIFIED: u64 = 1 << 32;
/// The cell is a wall (read, or the padding border).
const BLOCKED: u64 = 2 << 32;
/// The distance is tentative.
const TOUCHED: u64 = 4 << 32;
/// The distance is exact.
const CLOSED: u64 = 8 << 32;
/// Buckets of the circular queue: a power of two above the largest step of `f`.
const BUCKETS: usize = 256;
const _: () = assert!(BUCKETS > 2 * DIAGONAL_UNITS as usize);
/// `h` per diagonal beyond a side: `DIAGONAL_UNITS - SIDE_UNITS`.
const DIAGONAL_EXTRA: u32 = DIAGONAL_UNITS - SIDE_UNITS;

/// What [`LazyField::bound_at`] knows of a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldBound {
    /// Settled: the distance, metres (`None`: the goal cannot be reached from it).
    Exact(Option<f64>),
    /// Not settled yet: the distance is at least this, metres.
    AtLeast(f64),
}

/// A distance field from one goal cell, settled on demand. See the module docs.
#[derive(Debug, Clone, Default)]
pub struct LazyField {
    geometry: Option<GridGeometry>,
    factor: u32,
    /// Field cells along x and y.
    dims: (usize, usize),
    /// Padded row length (`dims.0 + 2`).
    pw: usize,
    /// The start's padded field cell (x, y): the backward search's target.
    target: (u32, u32),
    /// The goal's padded field cell (x, y).
    goal: (u32, u32),
    /// Per padded field cell: the flags above and, when `TOUCHED`, the distance (one
    /// load per neighbour).
    cells: Vec<u64>,
    /// Entries (padded cell x | y << 16, g) by `f % BUCKETS`.
    buckets: Vec<Vec<(u32, u32)>>,
    /// The `f` being popped.
    f: u32,
    /// Entries in the buckets (stale ones included).
    pending: usize,
    /// Cells closed since the reset.
    settled: u32,
}

impl LazyField {
    /// An empty field (every query unreachable until reset).
    pub fn new() -> Self {
        Self::default()
    }

    /// Start over on `view` coarsened by `factor` from view cell `goal`, growing toward view
    /// cell `start`. Costs two `memset`s of the field and nothing else until queried. A goal
    /// outside the grid leaves every cell unreachable.
    pub fn reset(&mut self, view: &GridView<'_>, goal: (u32, u32), start: (u32, u32), factor: u32) {
        let g = view.geometry;
        let f = factor.max(1) as usize;
        let (w, h) = ((g.width as usize).div_ceil(f), (g.height as usize).div_ceil(f));
        // Cells are addressed by 16-bit padded coordinates in the queue.
        let fits = w + 2 <= usize::from(u16::MAX) && h + 2 <= usize::from(u16::MAX);
        self.geometry = Some(g);
        self.factor = f as u32;
        self.dims = (w, h);
        self.pw = w + 2;
        self.target = ((start.0 as usize / f + 1) as u32, (start.1 as usize / f + 1) as u32);
        self.cells.clear();
        self.cells.resize(self.pw * (h + 2), 0);
        self.buckets.resize_with(BUCKETS, Vec::new);
        self.buckets.iter_mut().for_each(Vec::clear);
        self.f = 0;
        self.pending = 0;
        self.settled = 0;
        if goal.0 >= g.width || goal.1 >= g.height || view.cells.len() != g.len() || !fits {
            // Nothing to grow: every query answers unreachable.
            self.geometry = None;
            return;
        }
        let pw = self.pw;
        for x in 0..pw {
            self.cells[x] = CLASSIFIED | BLOCKED;
            self.cells[(h + 1) * pw + x] = CLASSIFIED | BLOCKED;
        }
        for y in 0..h + 2 {
            self.cells[y * pw] = CLASSIFIED | BLOCKED;
            self.cells[y * pw + w + 1] = CLASSIFIED | BLOCKED;
        }
        let (gx, gy) = (goal.0 as usize / f + 1, goal.1 as usize / f + 1);
        let i = gy * pw + gx;
        self.goal = (gx as u32, gy as u32);
        self.cells[i] |= TOUCHED;
        self.f = self.octile(gx as u32, gy as u32);
        self.buckets[self.f as usize % BUCKETS].push((gx as u32 | (gy as u32) << 16, 0));
        self.pending = 1;
    }

    /// Field cells closed so far (exact distances known).
    pub fn settled(&self) -> u32 {
        self.settled
    }

    /// Cells of the view per field cell along each axis.
    pub fn factor(&self) -> u32 {
        self.factor
    }

    /// Distance from view cell `(x, y)` to the goal in field units, growing the field as
    /// far as needed; [`UNREACHABLE`] when the goal cannot be reached or the cell is off
    /// the grid. The same value [`DistanceField::units`] holds for the cell.
    pub fn units_at_cell(&mut self, view: &GridView<'_>, x: u32, y: u32) -> u32 {
        let Some(g) = self.geometry else { return UNREACHABLE };
        if x >= g.width || y >= g.height {
            return UNREACHABLE;
        }
        let f = self.factor as usize;
        self.query(view, (y as usize / f + 1) * self.pw + x as usize / f + 1)
    }

    /// Distance from view cell `(x, y)` to the goal, metres, as [`DistanceField::metres`].
    pub fn metres(&mut self, view: &GridView<'_>, x: u32, y: u32) -> Option<f64> {
        let u = self.units_at_cell(view, x, y);
        self.to_metres(u)
    }

    /// Distance from the cell holding ENU point `p` to the goal, metres, as
    /// [`DistanceField::metres_at`] (the same cell arithmetic, so the same value).
    pub fn metres_at(&mut self, view: &GridView<'_>, p: Point2) -> Option<f64> {
        let i = self.index_at(p)?;
        let u = self.query(view, i);
        self.to_metres(u)
    }

    /// The padded field cell of ENU point `p`, by [`DistanceField::metres_at`]'s cell
    /// arithmetic; `None` off the grid.
    fn index_at(&self, p: Point2) -> Option<usize> {
        let i = padded_cell(&self.geometry?, self.factor, self.pw, p)?;
        (i < self.cells.len()).then_some(i)
    }

    /// What the field knows of the cell holding `p` without growing: its exact distance
    /// (metres, `None` when unreachable or off the grid) once settled, else a lower bound.
    pub fn bound_at(&mut self, view: &GridView<'_>, p: Point2) -> FieldBound {
        self.tighten_at(view, p, 0.0)
    }

    /// Like [`LazyField::bound_at`], growing the field until the cell is settled or its lower
    /// bound reaches `need_m` metres (`f64::INFINITY`: until settled).
    pub fn tighten_at(&mut self, view: &GridView<'_>, p: Point2, need_m: f64) -> FieldBound {
        let Some(i) = self.index_at(p) else { return FieldBound::Exact(None) };
        let Some(g) = self.geometry else { return FieldBound::Exact(None) };
        let s = self.cells[i];
        if s & CLOSED != 0 {
            return FieldBound::Exact(self.to_metres(s as u32));
        }
        let (x, y) = ((i % self.pw) as u32, (i / self.pw) as u32);
        if s & TOUCHED == 0 && !self.open_at(view, x, y) {
            return FieldBound::Exact(None);
        }
        let per_unit = g.resolution_m * f64::from(self.factor) / f64::from(SIDE_UNITS);
        // Units at or above `need_m` (saturating: an infinite need grows to the end).
        let need = (need_m / per_unit).ceil().min(f64::from(u32::MAX - 1)).max(0.0) as u32;
        let to_goal = SIDE_UNITS * x.abs_diff(self.goal.0).max(y.abs_diff(self.goal.1))
            + DIAGONAL_EXTRA * x.abs_diff(self.goal.0).min(y.abs_diff(self.goal.1));
        let to_target = self.octile(x, y);
        loop {
            if self.cells[i] & CLOSED != 0 {
                return FieldBound::Exact(self.to_metres(self.cells[i] as u32));
            }
            if self.pending == 0 {
                return FieldBound::Exact(None);
            }
            // Every cell whose distance plus octile distance to the target is below `f` is
            // closed, and no path is shorter than the octile distance.
            let lower = self.f.saturating_sub(to_target).max(to_goal);
            if lower >= need {
                // The same arithmetic as an exact value's, so a bound never rounds above it.
                return FieldBound::AtLeast(
                    f64::from(lower) * g.resolution_m * f64::from(self.factor) / f64::from(SIDE_UNITS),
                );
            }
            self.expand_next(view);
        }
    }

    fn to_metres(&self, u: u32) -> Option<f64> {
        let g = self.geometry?;
        (u != UNREACHABLE).then(|| f64::from(u) * g.resolution_m * f64::from(self.factor) / f64::from(SIDE_UNITS))
    }

    /// Octile distance in field units from padded cell (x, y) to the target.
    #[inline]
    fn octile(&self, x: u32, y: u32) -> u32 {
        let dx = x.abs_diff(self.target.0);
        let dy = y.abs_diff(self.target.1);
        SIDE_UNITS * dx.max(dy) + DIAGONAL_EXTRA * dx.min(dy)
    }

    /// Whether padded cell (x, y) is open, reading its wall status from the view on first
    /// touch.
    #[inline(always)]
    fn open_at(&mut self, view: &GridView<'_>, x: u32, y: u32) -> bool {
        let i = y as usize * self.pw + x as usize;
        if self.cells[i] & CLASSIFIED != 0 {
            return self.cells[i] & BLOCKED == 0;
        }
        self.classify(view, i, x, y)
    }

    /// Read the wall status of padded cell `i` at (x, y), not on the border (those are
    /// classified at reset, so x, y >= 1): open unless every view cell in it is occupied.
    fn classify(&mut self, view: &GridView<'_>, i: usize, x: u32, y: u32) -> bool {
        let f = self.factor as usize;
        let g = view.geometry;
        let (fw, fh) = (g.width as usize, g.height as usize);
        let (x0, y0) = ((x as usize - 1) * f, (y as usize - 1) * f);
        let occ = CellState::Occupied as u8;
        let c = view.cells;
        let open = if f == 2 && x0 + 2 <= fw && y0 + 2 <= fh {
            let r = y0 * fw + x0;
            c[r] != occ || c[r + 1] != occ || c[r + fw] != occ || c[r + fw + 1] != occ
        } else {
            (y0..(y0 + f).min(fh)).any(|y| c[y * fw + x0..y * fw + (x0 + f).min(fw)].iter().any(|&b| b != occ))
        };
        self.cells[i] |= CLASSIFIED | if open { 0 } else { BLOCKED };
        open
    }

    /// The exact distance of padded cell `i`, resuming the backward search until it is
    /// closed or the reachable cells run out.
    fn query(&mut self, view: &GridView<'_>, i: usize) -> u32 {
        let s = self.cells[i];
        if s & CLOSED != 0 {
            return s as u32;
        }
        if s & TOUCHED == 0 {
            let (x, y) = ((i % self.pw) as u32, (i / self.pw) as u32);
            if !self.open_at(view, x, y) {
                return UNREACHABLE;
            }
        }
        while self.cells[i] & CLOSED == 0 {
            if !self.expand_next(view) {
                return UNREACHABLE;
            }
        }
        self.cells[i] as u32
    }

    /// Close the next cell of the backward search and relax its neighbours; false when
    /// the queue is empty (every reachable cell is closed).
    fn expand_next(&mut self, view: &GridView<'_>) -> bool {
        let (xy, g) = loop {
            if self.pending == 0 {
                return false;
            }
            let b = self.f as usize % BUCKETS;
            match self.buckets[b].pop() {
                Some(e) => {
                    self.pending -= 1;
                    let i = (e.0 >> 16) as usize * self.pw + (e.0 & 0xffff) as usize;
                    let c = self.cells[i];
                    if c & CLOSED == 0 && c as u32 == e.1 {
                        break e;
                    }
                }
                None => self.f += 1,
            }
        };
        let (x, y) = (xy & 0xffff, xy >> 16);
        let i = y as usize * self.pw + x as usize;
        self.cells[i] |= CLOSED;
        self.settled += 1;
        let ol = self.open_at(view, x - 1, y);
        let or = self.open_at(view, x + 1, y);
        let od = self.open_at(view, x, y - 1);
        let ou = self.open_at(view, x, y + 1);
        if ol {
            self.relax(x - 1, y, g + SIDE_UNITS);
        }
        if or {
            self.relax(x + 1, y, g + SIDE_UNITS);
        }
        if od {
            self.relax(x, y - 1, g + SIDE_UNITS);
        }
        if ou {
            self.relax(x, y + 1, g + SIDE_UNITS);
        }
        let d = g + DIAGONAL_UNITS;
        if ol && od && self.open_at(view, x - 1, y - 1) {
            self.relax(x - 1, y - 1, d);
        }
        if or && od && self.open_at(view, x + 1, y - 1) {
            self.relax(x + 1, y - 1, d);
        }
        if ol && ou && self.open_at(view, x - 1, y + 1) {
            self.relax(x - 1, y + 1, d);
        }
        if or && ou && self.open_at(view, x + 1, y + 1) {
            self.relax(x + 1, y + 1, d);
        }
        true
    }

    #[inline(always)]
    fn relax(&mut self, x: u32, y: u32, nd: u32) {
        let j = y as usize * self.pw + x as usize;
        let c = self.cells[j];
        if c & TOUCHED == 0 || nd < c as u32 {
            self.cells[j] = (c & !u64::from(u32::MAX)) | TOUCHED | u64::from(nd);
            let f = nd + self.octile(x, y);
            self.buckets[f as usize % BUCKETS].push((x | y << 16, nd));
            self.pending += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DistanceField;

    /// The full field's value for the same view cell, for comparing the two in tests.
    fn full_units(field: &DistanceField, x: u32, y: u32) -> u32 {
        let f = field.factor() as usize;
        let g = field.geometry().expect("computed");
        let w = (g.width as usize).div_ceil(f);
        field.units()[(y as usize / f + 1) * (w + 2) + x as usize / f + 1]
    }

    fn grid(w: u32, h: u32, cells: &[u8]) -> GridView<'_> {
        GridView::new(GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: w, height: h }, cells)
            .unwrap()
    }

    /// A deterministic pseudo-random map: walls as random rectangles.
    fn random_map(w: u32, h: u32, seed: u64, walls: usize) -> Vec<u8> {
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut next = move |n: u32| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 33) % u64::from(n)) as u32
        };
        let mut cells = vec![CellState::Unknown as u8; (w * h) as usize];
        for _ in 0..walls {
            let (x0, y0) = (next(w), next(h));
            let (lx, ly) = if next(2) == 0 { (1 + next(w / 2), 1 + next(3)) } else { (1 + next(3), 1 + next(h / 2)) };
            for y in y0..(y0 + ly).min(h) {
                for x in x0..(x0 + lx).min(w) {
                    cells[(y * w + x) as usize] = CellState::Occupied as u8;
                }
            }
        }
        for c in cells.iter_mut() {
            if *c == 0 && next(4) == 0 {
                *c = CellState::Free as u8;
            }
        }
        cells
    }

    #[test]
    fn lazy_values_equal_the_full_field_on_random_maps() {
        for seed in 0..40u64 {
            let (w, h) = (37 + (seed % 5) as u32, 29 + (seed % 7) as u32);
            let cells = random_map(w, h, seed, 12);
            let v = grid(w, h, &cells);
            let goal = ((seed * 7 % u64::from(w)) as u32, (seed * 3 % u64::from(h)) as u32);
            let start = ((seed * 11 % u64::from(w)) as u32, (seed * 13 % u64::from(h)) as u32);
            for factor in [1, 2, 3] {
                let mut full = DistanceField::new();
                full.compute_coarse(&v, goal, factor);
                let mut lazy = LazyField::new();
                lazy.reset(&v, goal, start, factor);
                // The start first (as the planner asks), then every cell in a scrambled order.
                assert_eq!(lazy.units_at_cell(&v, start.0, start.1), full_units(&full, start.0, start.1));
                for k in 0..w * h {
                    let c = (k * 7919) % (w * h);
                    let (x, y) = (c % w, c / w);
                    assert_eq!(
                        lazy.units_at_cell(&v, x, y),
                        full_units(&full, x, y),
                        "seed {seed} factor {factor} cell ({x}, {y})"
                    );
                    assert_eq!(lazy.metres(&v, x, y), full.metres(x, y));
                }
            }
        }
    }

    #[test]
    fn bounds_never_exceed_the_distance_and_tighten_to_it() {
        for seed in 0..20u64 {
            let (w, h) = (41, 33);
            let cells = random_map(w, h, seed, 14);
            let v = grid(w, h, &cells);
            let (goal, start) = ((3, 5), (37, 28));
            let mut full = DistanceField::new();
            full.compute_coarse(&v, goal, 2);
            let mut lazy = LazyField::new();
            lazy.reset(&v, goal, start, 2);
            for k in 0..w * h {
                let c = (k * 7919) % (w * h);
                let p = v.geometry.center_of(c % w, c / w);
                let exact = full.metres_at(p);
                match lazy.bound_at(&v, p) {
                    FieldBound::Exact(m) => assert_eq!(m, exact),
                    FieldBound::AtLeast(m) => assert!(exact.is_none_or(|e| m <= e), "bound {m} above {exact:?}"),
                }
                // Asking for a bound of 3 m more either settles the cell or raises the bound.
                let need = exact.map_or(10.0, |e| e.min(3.0 + (c % 5) as f64));
                match lazy.tighten_at(&v, p, need) {
                    FieldBound::Exact(m) => assert_eq!(m, exact),
                    FieldBound::AtLeast(m) => assert!(m >= need - 1e-9 && exact.is_none_or(|e| m <= e)),
                }
                assert_eq!(lazy.tighten_at(&v, p, f64::INFINITY), FieldBound::Exact(exact));
            }
        }
    }

    #[test]
    fn only_a_band_around_the_route_is_settled_on_an_open_map() {
        let cells = vec![0u8; 200 * 200];
        let v = grid(200, 200, &cells);
        let mut lazy = LazyField::new();
        lazy.reset(&v, (180, 100), (20, 100), 1);
        assert_eq!(lazy.units_at_cell(&v, 20, 100), 160 * SIDE_UNITS);
        assert!(lazy.settled() < 2_000, "settled {} of 40 000", lazy.settled());
        // Asking for a far cell grows the field further, with the full field's value.
        let mut full = DistanceField::new();
        full.compute(&v, (180, 100));
        assert_eq!(lazy.units_at_cell(&v, 0, 0), full_units(&full, 0, 0));
        assert_eq!(lazy.metres_at(&v, Point2::new(0.2, 0.2)), full.metres_at(Point2::new(0.2, 0.2)));
        assert_eq!(lazy.metres_at(&v, Point2::new(100.0, 1.0)), None, "outside");
    }

    #[test]
    fn enclosed_cells_and_off_grid_goals_are_unreachable() {
        let mut boxed = vec![0u8; 25];
        for (x, y) in [(1, 0), (1, 1), (0, 1)] {
            boxed[y * 5 + x] = 2;
        }
        let v = grid(5, 5, &boxed);
        let mut lazy = LazyField::new();
        lazy.reset(&v, (0, 0), (4, 4), 1);
        assert_eq!(lazy.units_at_cell(&v, 4, 4), UNREACHABLE);
        assert_eq!(lazy.units_at_cell(&v, 1, 1), UNREACHABLE, "a wall");
        assert_eq!(lazy.units_at_cell(&v, 0, 0), 0);
        lazy.reset(&v, (9, 9), (0, 0), 1);
        assert_eq!(lazy.metres(&v, 0, 0), None, "goal outside the grid");
        // A goal inside a wall is still seeded and left through its open neighbours.
        let mut walled = vec![0u8; 25];
        walled[2 * 5 + 2] = 2;
        let v = grid(5, 5, &walled);
        lazy.reset(&v, (2, 2), (0, 0), 1);
        assert_eq!(lazy.units_at_cell(&v, 2, 2), 0);
        assert_eq!(lazy.units_at_cell(&v, 0, 0), 2 * DIAGONAL_UNITS);
    }
}
