//! Which search node a lattice state (cell, heading bin) maps to in the current search.
//!
//! A dense `cells x bins` table is one lookup but tens of megabytes (6.5 M states at 72
//! bins), so almost every lookup misses the caches. Here a cell the search reaches gets a
//! block of `bins` slots from a pool on first touch: the per-cell table is 4 bytes a cell
//! and the pool grows with the cells reached (a few thousand for a search with a good
//! heuristic), so both stay cache-resident. A new search clears only the cells the last
//! one touched.

const NONE: u32 = u32::MAX;

/// Lattice state → node id for one search; buffers are kept across searches.
#[derive(Debug, Clone, Default)]
pub(crate) struct StateIndex {
    bins: usize,
    /// Per cell: its block in `pool`, or `NONE`.
    block_of: Vec<u32>,
    /// Blocks of `bins` node ids (`NONE` when the state has no node).
    pool: Vec<u32>,
    /// Cells with a block, to clear at the next reset.
    touched: Vec<u32>,
}

impl StateIndex {
    /// Forget every state, for a search over `cells` cells and `bins` bins.
    pub(crate) fn reset(&mut self, cells: usize, bins: usize) {
        if self.block_of.len() != cells || self.bins != bins {
            self.block_of.clear();
            self.block_of.resize(cells, NONE);
            self.bins = bins;
        } else {
            for &c in &self.touched {
                self.block_of[c as usize] = NONE;
            }
        }
        self.touched.clear();
        self.pool.clear();
    }

    /// The node of state (`cell`, `bin`), if it has one.
    #[inline]
    pub(crate) fn get(&self, cell: usize, bin: usize) -> Option<u32> {
        let b = self.block_of[cell];
        if b == NONE {
            return None;
        }
        let id = self.pool[b as usize * self.bins + bin];
        (id != NONE).then_some(id)
    }

    /// Map state (`cell`, `bin`) to node `id`.
    #[inline]
    pub(crate) fn insert(&mut self, cell: usize, bin: usize, id: u32) {
        let mut b = self.block_of[cell];
        if b == NONE {
            b = (self.pool.len() / self.bins) as u32;
            self.block_of[cell] = b;
            self.touched.push(cell as u32);
            self.pool.resize(self.pool.len() + self.bins, NONE);
        }
        self.pool[b as usize * self.bins + bin] = id;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_map_to_nodes_until_reset() {
        let mut s = StateIndex::default();
        s.reset(10, 4);
        assert_eq!(s.get(3, 1), None);
        s.insert(3, 1, 7);
        s.insert(3, 2, 8);
        s.insert(9, 0, 9);
        assert_eq!((s.get(3, 1), s.get(3, 2), s.get(3, 0), s.get(9, 0)), (Some(7), Some(8), None, Some(9)));
        s.insert(3, 1, 11);
        assert_eq!(s.get(3, 1), Some(11));
        s.reset(10, 4);
        assert_eq!((s.get(3, 1), s.get(9, 0)), (None, None));
        s.insert(9, 3, 1);
        assert_eq!(s.get(9, 3), Some(1));
        s.reset(5, 2);
        assert_eq!(s.get(4, 1), None);
    }
}
