//! Tiles: fixed 64 x 64-cell blocks of the mission map, created on first evidence.

use glide_messages::grid::CellState;

/// Cells along one side of a tile. 64 keeps a tile's state bytes in 4 KiB and a 300-cell
/// window row within six tiles.
pub const TILE_CELLS: usize = 64;
const TILE_LEN: usize = TILE_CELLS * TILE_CELLS;

/// A mission-map cell: integer coordinates `floor(enu / resolution)`, unbounded in
/// practice (±2³¹ cells is ±10⁶ km at 0.5 m).
pub type CellIndex = (i32, i32);

/// Which tile holds a cell, and where inside it.
pub(crate) fn split(cell: CellIndex) -> ((i32, i32), usize) {
    let t = TILE_CELLS as i32;
    let key = (cell.0.div_euclid(t), cell.1.div_euclid(t));
    let local = cell.1.rem_euclid(t) as usize * TILE_CELLS + cell.0.rem_euclid(t) as usize;
    (key, local)
}

/// One tile: log-odds, evidence flags and the derived state byte of each cell, row-major.
/// The state byte is kept next to the log-odds so that the planning window copies rows of
/// bytes instead of thresholding floats.
#[derive(Debug, Clone)]
pub(crate) struct Tile {
    pub(crate) log_odds: [f32; TILE_LEN],
    pub(crate) flags: [u8; TILE_LEN],
    pub(crate) state: [u8; TILE_LEN],
}

impl Tile {
    pub(crate) fn new_boxed() -> Box<Tile> {
        Box::new(Tile { log_odds: [0.0; TILE_LEN], flags: [0; TILE_LEN], state: [CellState::Unknown as u8; TILE_LEN] })
    }
}

/// A tile as a keyframe holds it (serde has no arrays this long).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct TileState {
    log_odds: Vec<f32>,
    flags: Vec<u8>,
    state: Vec<u8>,
}

impl TileState {
    pub(crate) fn of(tile: &Tile) -> Self {
        Self { log_odds: tile.log_odds.to_vec(), flags: tile.flags.to_vec(), state: tile.state.to_vec() }
    }

    /// The tile; `None` when a buffer is not one tile long.
    pub(crate) fn into_tile(self) -> Option<Box<Tile>> {
        let mut tile = Tile::new_boxed();
        if self.log_odds.len() != TILE_LEN || self.flags.len() != TILE_LEN || self.state.len() != TILE_LEN {
            return None;
        }
        tile.log_odds.copy_from_slice(&self.log_odds);
        tile.flags.copy_from_slice(&self.flags);
        tile.state.copy_from_slice(&self.state);
        Some(tile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_handles_negative_cells() {
        assert_eq!(split((0, 0)), ((0, 0), 0));
        assert_eq!(split((-1, 0)), ((-1, 0), 63));
        assert_eq!(split((65, -1)), ((1, -1), 63 * 64 + 1));
    }
}
