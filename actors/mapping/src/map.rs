//! The persistent mission map: tiles of log-odds cells in the fleet ENU frame.

use std::collections::HashMap;

use glide_messages::geometry::Point2;
use glide_messages::grid::CellState;
use glide_messages::wire::{ObservedArea, ObstacleReport};

use crate::evidence::{Rules, Source, BLOCKED, LIDAR_OCCUPIED};
use crate::raster::{bounds, edge_cells, fill_spans, validate_polygon};
use crate::tile::{split, Tile, TileState};
use crate::{CellIndex, LidarWindow, MapInputError, MappingConfig, TILE_CELLS};

/// A half-open box of mission-map cells `[x0, x1) x [y0, y1)`; empty when `x0 >= x1` or
/// `y0 >= y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct CellRect {
    /// First column.
    pub x0: i32,
    /// First row.
    pub y0: i32,
    /// One past the last column.
    pub x1: i32,
    /// One past the last row.
    pub y1: i32,
}

impl CellRect {
    /// The empty box.
    pub const EMPTY: CellRect = CellRect { x0: 0, y0: 0, x1: 0, y1: 0 };

    /// True when the box holds no cell.
    pub const fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// The smallest box holding both.
    pub fn union(self, o: CellRect) -> CellRect {
        if self.is_empty() {
            return o;
        }
        if o.is_empty() {
            return self;
        }
        CellRect { x0: self.x0.min(o.x0), y0: self.y0.min(o.y0), x1: self.x1.max(o.x1), y1: self.y1.max(o.y1) }
    }

    /// The cells in both (possibly empty).
    pub fn intersect(self, o: CellRect) -> CellRect {
        CellRect { x0: self.x0.max(o.x0), y0: self.y0.max(o.y0), x1: self.x1.min(o.x1), y1: self.y1.min(o.y1) }
    }

    /// The box grown by `r` cells on every side.
    pub fn expand(self, r: i32) -> CellRect {
        if self.is_empty() {
            return self;
        }
        CellRect { x0: self.x0 - r, y0: self.y0 - r, x1: self.x1 + r, y1: self.y1 + r }
    }
}

/// A blocking area being held: the cells it covers, as inclusive row spans
/// `(row, first_col, last_col)`, and the time its hold ends.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct Hold {
    until_us: u64,
    spans: Vec<(i32, i32, i32)>,
}

/// The mission map. Grows without bound as evidence arrives (one 64 x 64 tile per touched
/// block, about 24 KiB each), and remembers which cells changed state since the planning
/// window last read it.
///
/// Blocking areas ([`MissionMap::add_blocked`]) are held in a short list beside the tiles;
/// the map never reads a clock, time reaches it as the `now_us` of
/// [`MissionMap::add_blocked`] and [`MissionMap::advance`].
#[derive(Debug, Clone)]
pub struct MissionMap {
    resolution_m: f64,
    max_extent_m: f64,
    rules: Rules,
    tiles: HashMap<(i32, i32), Box<Tile>>,
    dirty: CellRect,
    new_obstacles: bool,
    xs: Vec<f64>,
    mark: Vec<bool>,
    holds: Vec<Hold>,
    /// The earliest `until_us` in `holds`; `u64::MAX` when nothing is held.
    next_release_us: u64,
}

/// What a [`MissionMap`] has learnt, without what its config fixes: a keyframe of the
/// mission's recording ([`MissionMap::snapshot`], [`MissionMap::restore`]). Tiles are kept
/// sorted by their key, so that the same map always serialises to the same bytes (the map's
/// own table is a hash map whose order no output depends on: it is only looked up).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapState {
    tiles: Vec<((i32, i32), TileState)>,
    dirty: CellRect,
    new_obstacles: bool,
    holds: Vec<Hold>,
    next_release_us: u64,
}

impl MissionMap {
    /// An empty map (every cell unknown).
    pub fn new(config: &MappingConfig) -> Self {
        Self {
            resolution_m: config.resolution_m,
            max_extent_m: config.max_polygon_extent_m,
            rules: Rules::new(config),
            tiles: HashMap::new(),
            dirty: CellRect::EMPTY,
            new_obstacles: false,
            xs: Vec::new(),
            mark: Vec::new(),
            holds: Vec::new(),
            next_release_us: u64::MAX,
        }
    }

    /// What the map has learnt so far (everything but its config).
    pub fn snapshot(&self) -> MapState {
        let mut tiles: Vec<_> = self.tiles.iter().map(|(k, t)| (*k, TileState::of(t))).collect();
        tiles.sort_unstable_by_key(|(k, _)| *k);
        MapState {
            tiles,
            dirty: self.dirty,
            new_obstacles: self.new_obstacles,
            holds: self.holds.clone(),
            next_release_us: self.next_release_us,
        }
    }

    /// Take up what `state` says the map had learnt, in place of what it holds. A tile of
    /// the wrong size is refused whole and the map left as it was.
    pub fn restore(&mut self, state: MapState) -> Result<(), MapInputError> {
        let mut tiles = HashMap::with_capacity(state.tiles.len());
        for (key, tile) in state.tiles {
            tiles.insert(key, tile.into_tile().ok_or(MapInputError::BadSnapshot("a tile of the wrong size"))?);
        }
        self.tiles = tiles;
        self.dirty = state.dirty;
        self.new_obstacles = state.new_obstacles;
        self.holds = state.holds;
        self.next_release_us = state.next_release_us;
        Ok(())
    }

    /// Cell edge, metres.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The cell holding ENU point `p`.
    pub fn cell_of(&self, p: Point2) -> CellIndex {
        ((p.x / self.resolution_m).floor() as i32, (p.y / self.resolution_m).floor() as i32)
    }

    /// The ENU centre of cell `c`.
    pub fn center_of(&self, c: CellIndex) -> Point2 {
        Point2::new((f64::from(c.0) + 0.5) * self.resolution_m, (f64::from(c.1) + 0.5) * self.resolution_m)
    }

    /// What is known about cell `c` (not dilated).
    pub fn state(&self, c: CellIndex) -> CellState {
        let (key, local) = split(c);
        self.tiles.get(&key).map_or(CellState::Unknown, |t| CellState::from_byte(t.state[local]))
    }

    /// What is known at ENU point `p` (not dilated).
    pub fn state_at(&self, p: Point2) -> CellState {
        self.state(self.cell_of(p))
    }

    /// The log-odds of cell `c` (0 when never observed).
    pub fn log_odds(&self, c: CellIndex) -> f32 {
        let (key, local) = split(c);
        self.tiles.get(&key).map_or(0.0, |t| t.log_odds[local])
    }

    /// True when the cell's obstacle evidence comes from LiDAR.
    pub fn lidar_occupied(&self, c: CellIndex) -> bool {
        let (key, local) = split(c);
        self.tiles.get(&key).is_some_and(|t| t.flags[local] & LIDAR_OCCUPIED != 0)
    }

    /// True while the cell lies in a held blocking area ([`MissionMap::add_blocked`]).
    pub fn blocked(&self, c: CellIndex) -> bool {
        let (key, local) = split(c);
        self.tiles.get(&key).is_some_and(|t| t.flags[local] & BLOCKED != 0)
    }

    /// When the earliest hold ends (the first `now_us` at which [`MissionMap::advance`]
    /// releases something); `None` when nothing is held.
    pub fn next_release_us(&self) -> Option<u64> {
        (!self.holds.is_empty()).then_some(self.next_release_us)
    }

    /// Number of tiles allocated so far.
    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Add one observation of one cell (cells beyond ±2²⁹ are ignored).
    pub fn observe(&mut self, c: CellIndex, occupied: bool, source: Source) {
        self.observe_span(c.1, c.0, c.0, occupied, source);
    }

    /// Add an aerial obstacle report: its polygon (cells whose centre is inside, plus the
    /// cells its boundary crosses) gets one hit each.
    pub fn add_obstacle_report(&mut self, report: &ObstacleReport) -> Result<(), MapInputError> {
        self.add_obstacle_polygon(&report.footprint, Source::Aerial)
    }

    /// Add one hit to every cell a polygon covers or touches.
    pub fn add_obstacle_polygon(&mut self, poly: &[Point2], source: Source) -> Result<(), MapInputError> {
        validate_polygon(poly, self.max_extent_m)?;
        let (lo, hi) = bounds(poly);
        let (x0, y0) = self.cell_of(lo);
        let (x1, y1) = self.cell_of(hi);
        let (w, h) = ((x1 - x0 + 1) as usize, (y1 - y0 + 1) as usize);
        // One hit per cell even where fill and boundary overlap: mark first, apply once.
        let mut mark = std::mem::take(&mut self.mark);
        mark.clear();
        mark.resize(w * h, false);
        let mut xs = std::mem::take(&mut self.xs);
        fill_spans(poly, self.resolution_m, &mut xs, |row, a, b| {
            for col in a.max(x0)..=b.min(x1) {
                mark[(row - y0) as usize * w + (col - x0) as usize] = true;
            }
        });
        edge_cells(poly, self.resolution_m, |(col, row)| {
            if (x0..=x1).contains(&col) && (y0..=y1).contains(&row) {
                mark[(row - y0) as usize * w + (col - x0) as usize] = true;
            }
        });
        for row in 0..h {
            let line = &mark[row * w..(row + 1) * w];
            let mut col = 0;
            while col < w {
                if !line[col] {
                    col += 1;
                    continue;
                }
                let start = col;
                while col < w && line[col] {
                    col += 1;
                }
                self.observe_span(y0 + row as i32, x0 + start as i32, x0 + col as i32 - 1, true, source);
            }
        }
        self.xs = xs;
        self.mark = mark;
        Ok(())
    }

    /// Add a scout's observed footprint: one aerial miss for every cell whose centre is
    /// inside it. Obstacles reported in the same footprint arrive as their own reports.
    pub fn add_observed_area(&mut self, area: &ObservedArea) -> Result<(), MapInputError> {
        self.add_free_polygon(&area.footprint, Source::Aerial)
    }

    /// Add one miss to every cell whose centre lies inside a polygon.
    pub fn add_free_polygon(&mut self, poly: &[Point2], source: Source) -> Result<(), MapInputError> {
        validate_polygon(poly, self.max_extent_m)?;
        let mut xs = std::mem::take(&mut self.xs);
        let mut spans = Vec::new();
        fill_spans(poly, self.resolution_m, &mut xs, |row, a, b| spans.push((row, a, b)));
        for (row, a, b) in spans {
            self.observe_span(row, a, b, false, source);
        }
        self.xs = xs;
        Ok(())
    }

    /// Add a LiDAR local window: a hit for every occupied cell, a miss for every free one,
    /// nothing for unknown ones. The window may have any axis-aligned geometry; each of its
    /// cells lands in the map cell holding its centre.
    pub fn add_lidar(&mut self, window: &LidarWindow) -> Result<(), MapInputError> {
        window.validate()?;
        let g = window.geometry;
        for y in 0..g.height {
            for x in 0..g.width {
                let occupied = match window.state(x, y) {
                    CellState::Unknown => continue,
                    CellState::Free => false,
                    CellState::Occupied => true,
                };
                let c = self.cell_of(g.center_of(x, y));
                self.observe(c, occupied, Source::Lidar);
            }
        }
        Ok(())
    }

    /// Add a blocking area, the footprint of what immobilised the vehicle: every cell whose
    /// centre lies inside the polygon becomes occupied at once (the upper log-odds clamp)
    /// and is held so until `now_us + hold_us` (saturating): while held no miss lowers it,
    /// hits still apply ([`crate::evidence`]). The polygon is validated like the other
    /// polygon inputs; a rejected one changes nothing.
    ///
    /// Time first moves to `now_us` ([`MissionMap::advance`]). The covered cells are always
    /// reported as changed with new obstacles, even those that were occupied already: being
    /// stuck there is news to the planner. A polygon that covers no cell centre holds nothing.
    pub fn add_blocked(&mut self, poly: &[Point2], now_us: u64, hold_us: u64) -> Result<(), MapInputError> {
        validate_polygon(poly, self.max_extent_m)?;
        self.advance(now_us);
        let mut xs = std::mem::take(&mut self.xs);
        let mut spans = Vec::new();
        fill_spans(poly, self.resolution_m, &mut xs, |row, a, b| spans.push((row, a, b)));
        self.xs = xs;
        if spans.is_empty() {
            return Ok(());
        }
        let rules = self.rules;
        for &(row, a, b) in &spans {
            self.update_span(row, a, b, |l, f| rules.block(l, f));
            self.dirty = self.dirty.union(CellRect { x0: a, y0: row, x1: b + 1, y1: row + 1 });
        }
        self.new_obstacles = true;
        let until_us = now_us.saturating_add(hold_us);
        self.next_release_us = self.next_release_us.min(until_us);
        self.holds.push(Hold { until_us, spans });
        Ok(())
    }

    /// Move time to `now_us`: release every hold that ends at or before it. Released cells
    /// lose [`BLOCKED`] (unless another hold still covers them) and keep their log-odds, so
    /// they stay occupied until misses lower them; no cell changes state here. Costs one
    /// comparison while nothing is due; a `now_us` earlier than a previous one releases
    /// nothing.
    pub fn advance(&mut self, now_us: u64) {
        if now_us < self.next_release_us {
            return;
        }
        let (done, kept): (Vec<Hold>, Vec<Hold>) =
            std::mem::take(&mut self.holds).into_iter().partition(|h| h.until_us <= now_us);
        let rules = self.rules;
        for h in &done {
            self.update_flags(&h.spans, |f| rules.release(f));
        }
        // Cells where a released hold overlapped one still held keep their flag.
        for h in &kept {
            self.update_flags(&h.spans, |f| *f |= BLOCKED);
        }
        self.next_release_us = kept.iter().map(|h| h.until_us).min().unwrap_or(u64::MAX);
        self.holds = kept;
    }

    /// The cells that changed state since the last call, and whether any became occupied;
    /// `None` when nothing changed.
    pub fn take_changes(&mut self) -> Option<(CellRect, bool)> {
        if self.dirty.is_empty() {
            return None;
        }
        let out = (self.dirty, self.new_obstacles);
        self.dirty = CellRect::EMPTY;
        self.new_obstacles = false;
        Some(out)
    }

    /// Copy the state bytes of cells `x0..x0 + out.len()` of `row` into `out` (unknown where
    /// no tile exists).
    pub(crate) fn copy_row(&self, row: i32, x0: i32, out: &mut [u8]) {
        let t = TILE_CELLS as i32;
        let mut col = x0;
        let end = x0 + out.len() as i32;
        while col < end {
            let (key, local) = split((col, row));
            let seg_end = ((key.0 + 1) * t).min(end);
            let n = (seg_end - col) as usize;
            let dst = &mut out[(col - x0) as usize..(col - x0) as usize + n];
            match self.tiles.get(&key) {
                Some(tile) => dst.copy_from_slice(&tile.state[local..local + n]),
                None => dst.fill(CellState::Unknown as u8),
            }
            col = seg_end;
        }
    }

    fn observe_span(&mut self, row: i32, c0: i32, c1: i32, occupied: bool, source: Source) {
        let rules = self.rules;
        self.update_span(row, c0, c1, |l, f| rules.observe(l, f, occupied, source));
    }

    /// Change the flags of the existing cells of `spans`; states stay as they are.
    fn update_flags(&mut self, spans: &[(i32, i32, i32)], mut f: impl FnMut(&mut u8)) {
        for &(row, c0, c1) in spans {
            for col in c0..=c1 {
                let (key, local) = split((col, row));
                if let Some(tile) = self.tiles.get_mut(&key) {
                    f(&mut tile.flags[local]);
                }
            }
        }
    }

    /// Apply `update` to the log-odds and flags of cells `c0..=c1` of `row`, creating tiles
    /// as needed, and record the cells whose state changed.
    fn update_span(&mut self, row: i32, c0: i32, c1: i32, mut update: impl FnMut(&mut f32, &mut u8)) {
        // Cells this far out come only from a direct `observe` call with a wild index;
        // ignoring them keeps the tile arithmetic below far from overflow.
        const LIMIT: i32 = i32::MAX / 4;
        if [row, c0, c1].iter().any(|v| !(-LIMIT..=LIMIT).contains(v)) {
            return;
        }
        let t = TILE_CELLS as i32;
        let mut col = c0;
        while col <= c1 {
            let (key, local) = split((col, row));
            let seg_end = ((key.0 + 1) * t - 1).min(c1);
            let tile = self.tiles.entry(key).or_insert_with(Tile::new_boxed);
            let (mut first, mut last) = (i32::MAX, i32::MIN);
            for k in 0..=(seg_end - col) as usize {
                let i = local + k;
                update(&mut tile.log_odds[i], &mut tile.flags[i]);
                let s = self.rules.state(tile.log_odds[i]) as u8;
                if s != tile.state[i] {
                    tile.state[i] = s;
                    self.new_obstacles |= s == CellState::Occupied as u8;
                    first = first.min(col + k as i32);
                    last = last.max(col + k as i32);
                }
            }
            if first <= last {
                self.dirty = self.dirty.union(CellRect { x0: first, y0: row, x1: last + 1, y1: row + 1 });
            }
            col = seg_end + 1;
        }
    }
}
