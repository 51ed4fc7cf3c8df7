//! The planning window: a dilated, ego-centred view of the mission map.

use glide_messages::area::Area;
use glide_messages::geometry::{CellBox, Point2};
use glide_messages::grid::{CellState, GridGeometry, GridView};
use glide_messages::local::MapChange;

use crate::{CellIndex, CellRect, MappingConfig, MissionMap};

/// The planning window. Holds two buffers it reuses for the whole mission: `raw`, the
/// map's state bytes over the window plus a margin as wide as the dilation, and `cells`, the
/// published grid in which every cell within the dilation radius of an occupied map cell is
/// occupied. Cells that scroll out are not lost: they live on in the [`MissionMap`].
///
/// The dilation disc holds every cell whose centre lies within `radius + half a cell` of the
/// occupied cell's centre: an obstacle may sit anywhere in its cell, so the half cell keeps
/// the vehicle's centre line at least `radius` from it.
///
/// With an operating area, every cell whose centre lies outside it reads occupied (and is
/// dilated like an obstacle), and the window is placed to cover as much of the area as it
/// can: along an axis where the area fits, it covers the area whole and never moves; along
/// one where it does not, it follows the vehicle but stays within the area's extent.
#[derive(Debug, Clone)]
pub struct PlanningWindow {
    width: u32,
    height: u32,
    resolution_m: f64,
    pad: i32,
    recenter: i32,
    origin: Option<CellIndex>,
    raw: Vec<u8>,
    cells: Vec<u8>,
    disc: Vec<(i32, i32)>,
    seq: u64,
    area: Option<Area>,
    crossings: Vec<f64>,
}

/// What a [`PlanningWindow`] holds between refreshes, without what its config fixes: where
/// it stands and its two buffers (a refresh updates them in place, so they are state).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowState {
    origin: Option<CellIndex>,
    raw: Vec<u8>,
    cells: Vec<u8>,
    seq: u64,
}

impl PlanningWindow {
    /// A window of the configured size that dilates obstacles by `inflation_radius_m`.
    pub fn new(config: &MappingConfig, inflation_radius_m: f64) -> Self {
        let r = inflation_radius_m.max(0.0) / config.resolution_m + 0.5;
        let pad = r.ceil() as i32;
        let mut disc = Vec::new();
        for dy in -pad..=pad {
            for dx in -pad..=pad {
                if f64::from(dx * dx + dy * dy) <= r * r {
                    disc.push((dx, dy));
                }
            }
        }
        let (w, h) = (config.window_width_cells, config.window_height_cells);
        let raw_len = (w as usize + 2 * pad as usize) * (h as usize + 2 * pad as usize);
        Self {
            width: w,
            height: h,
            resolution_m: config.resolution_m,
            pad,
            recenter: config.recenter_threshold_cells as i32,
            origin: None,
            raw: vec![CellState::Unknown as u8; raw_len],
            cells: vec![CellState::Unknown as u8; w as usize * h as usize],
            disc,
            seq: 0,
            area: None,
            crossings: Vec::new(),
        }
    }

    /// Where the window stands and what it holds (everything but its config).
    pub fn snapshot(&self) -> WindowState {
        WindowState { origin: self.origin, raw: self.raw.clone(), cells: self.cells.clone(), seq: self.seq }
    }

    /// Take up `state` in place of what the window holds; buffers of another size than this
    /// window's (another config) are refused and the window left as it was.
    pub fn restore(&mut self, state: WindowState) -> Result<(), crate::MapInputError> {
        if state.raw.len() != self.raw.len() || state.cells.len() != self.cells.len() {
            return Err(crate::MapInputError::BadSnapshot("a planning window of another size"));
        }
        self.origin = state.origin;
        self.raw = state.raw;
        self.cells = state.cells;
        self.seq = state.seq;
        Ok(())
    }

    /// Bound the window by `area` (or no longer); the next refresh rebuilds it whole.
    pub fn set_area(&mut self, area: Option<Area>) {
        self.area = area;
        self.origin = None;
    }

    /// The operating area, if any.
    pub fn area(&self) -> Option<&Area> {
        self.area.as_ref()
    }

    /// Whether the window, once placed, covers the whole operating area (false without one).
    pub fn encloses_area(&self) -> bool {
        let (Some(o), Some((a0, a1))) = (self.origin, self.area_cells()) else { return false };
        a0.0 >= o.0 && a0.1 >= o.1 && a1.0 <= o.0 + self.width as i32 && a1.1 <= o.1 + self.height as i32
    }

    /// The cells the area's bounding box spans: first and one past the last, per axis.
    fn area_cells(&self) -> Option<(CellIndex, CellIndex)> {
        let (min, max) = self.area.as_ref()?.bounds();
        let r = self.resolution_m;
        let lo = ((min.x / r).floor() as i32, (min.y / r).floor() as i32);
        let hi = ((max.x / r).ceil() as i32, (max.y / r).ceil() as i32);
        Some((lo, hi))
    }

    /// Where the window goes for a vehicle in cell `ego`: centred on it, then moved to
    /// cover the area (see the type's docs).
    fn placement(&self, ego: CellIndex) -> CellIndex {
        let centred = (ego.0 - self.width as i32 / 2, ego.1 - self.height as i32 / 2);
        let Some((lo, hi)) = self.area_cells() else { return centred };
        let axis = |want: i32, lo: i32, hi: i32, size: i32| {
            if hi - lo <= size {
                lo - (size - (hi - lo)) / 2
            } else {
                want.clamp(lo, hi - size)
            }
        };
        (axis(centred.0, lo.0, hi.0, self.width as i32), axis(centred.1, lo.1, hi.1, self.height as i32))
    }

    /// Where the window lies now (at the ENU origin before the first refresh).
    pub fn geometry(&self) -> GridGeometry {
        let (ox, oy) = self.origin.unwrap_or((0, 0));
        GridGeometry {
            origin: Point2::new(f64::from(ox) * self.resolution_m, f64::from(oy) * self.resolution_m),
            resolution_m: self.resolution_m,
            width: self.width,
            height: self.height,
        }
    }

    /// The published grid.
    pub fn view(&self) -> GridView<'_> {
        GridView { geometry: self.geometry(), cells: &self.cells }
    }

    /// The published cell bytes (row-major from the south-west corner).
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    /// Grid sequence number: increases with every refresh that changed the window.
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// The mission-map cell of window cell (0, 0), once placed.
    pub fn origin_cell(&self) -> Option<CellIndex> {
        self.origin
    }

    /// Dilation radius in cells (the margin the raw buffer keeps around the window).
    pub fn inflation_cells(&self) -> u32 {
        self.pad as u32
    }

    /// Bring the window up to date with the map and the vehicle's position. Re-centres the
    /// window (rebuilding it whole) when the vehicle is more than the re-centre threshold off
    /// centre; otherwise redraws only what the map's changes reach. Returns the change
    /// notice, or `None` when the window did not change (or `ego` is not finite or beyond
    /// [`crate::raster::MAX_COORD_M`]).
    pub fn refresh(&mut self, map: &mut MissionMap, ego: Point2) -> Option<MapChange> {
        // A pose off the map (NaN, or beyond the map's bounds) cannot place the window.
        if crate::raster::check_bounds([ego]).is_err() {
            return None;
        }
        let want = self.placement(map.cell_of(ego));
        let changes = map.take_changes();
        let new_obstacles = changes.is_some_and(|(_, n)| n);
        let recentre = match self.origin {
            None => true,
            Some(o) => (o.0 - want.0).abs().max((o.1 - want.1).abs()) > self.recenter,
        };
        let full = CellRect { x0: 0, y0: 0, x1: self.width as i32, y1: self.height as i32 };
        let region = if recentre {
            self.origin = Some(want);
            self.load_raw(
                map,
                CellRect { x0: -self.pad, y0: -self.pad, x1: full.x1 + self.pad, y1: full.y1 + self.pad },
            );
            full
        } else {
            let (dirty, _) = changes?;
            let o = self.origin.unwrap_or(want);
            let local = CellRect { x0: dirty.x0 - o.0, y0: dirty.y0 - o.1, x1: dirty.x1 - o.0, y1: dirty.y1 - o.1 };
            let padded = full.expand(self.pad);
            self.load_raw(map, local.intersect(padded));
            let region = local.expand(self.pad).intersect(full);
            if region.is_empty() {
                return None;
            }
            region
        };
        self.dilate(region);
        self.seq += 1;
        let changed =
            CellBox { x0: region.x0 as u32, y0: region.y0 as u32, x1: region.x1 as u32, y1: region.y1 as u32 };
        Some(MapChange { seq: self.seq, changed, new_obstacles })
    }

    /// Copy map states into `raw` for `r` (window coordinates, within the padded window).
    fn load_raw(&mut self, map: &MissionMap, r: CellRect) {
        if r.is_empty() {
            return;
        }
        let o = self.origin.unwrap_or((0, 0));
        let rw = self.width as usize + 2 * self.pad as usize;
        for y in r.y0..r.y1 {
            let start = (y + self.pad) as usize * rw + (r.x0 + self.pad) as usize;
            let n = (r.x1 - r.x0) as usize;
            map.copy_row(o.1 + y, o.0 + r.x0, &mut self.raw[start..start + n]);
            if let Some(area) = &self.area {
                mask_outside(
                    area,
                    &mut self.crossings,
                    self.resolution_m,
                    o.1 + y,
                    o.0 + r.x0,
                    &mut self.raw[start..start + n],
                );
            }
        }
    }

    /// Recompute the published cells of `region` (window coordinates) from `raw`.
    fn dilate(&mut self, region: CellRect) {
        let (w, pad) = (self.width as usize, self.pad);
        let rw = w + 2 * pad as usize;
        let n = (region.x1 - region.x0) as usize;
        for y in region.y0..region.y1 {
            let src = (y + pad) as usize * rw + (region.x0 + pad) as usize;
            let dst = y as usize * w + region.x0 as usize;
            self.cells[dst..dst + n].copy_from_slice(&self.raw[src..src + n]);
        }
        let occ = CellState::Occupied as u8;
        let around = region.expand(pad);
        for y in around.y0..around.y1 {
            let row = (y + pad) as usize * rw;
            for x in around.x0..around.x1 {
                if self.raw[row + (x + pad) as usize] != occ {
                    continue;
                }
                for &(dx, dy) in &self.disc {
                    let (cx, cy) = (x + dx, y + dy);
                    if cx >= region.x0 && cx < region.x1 && cy >= region.y0 && cy < region.y1 {
                        self.cells[cy as usize * w + cx as usize] = occ;
                    }
                }
            }
        }
    }
}

/// Mark occupied the cells of `row` (map row `y`, first cell at map column `x0`) whose
/// centre lies outside `area`.
fn mask_outside(area: &Area, crossings: &mut Vec<f64>, res: f64, y: i32, x0: i32, row: &mut [u8]) {
    area.crossings_at((f64::from(y) + 0.5) * res, crossings);
    let occ = CellState::Occupied as u8;
    let mut spans = crossings.chunks_exact(2).peekable();
    for (i, cell) in row.iter_mut().enumerate() {
        let cx = (f64::from(x0) + i as f64 + 0.5) * res;
        while spans.peek().is_some_and(|s| s[1] < cx) {
            spans.next();
        }
        if !spans.peek().is_some_and(|s| s[0] <= cx) {
            *cell = occ;
        }
    }
}
