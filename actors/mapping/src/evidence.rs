//! The per-cell evidence rules: clamped log-odds plus the source of the evidence.
//!
//! Four rules go beyond OctoMap's plain log-odds sum:
//!
//! - **A LiDAR obstacle observation discards accumulated free belief** before adding its
//!   hit (`l = max(l, 0) + hit`): a cell seen free a hundred times must not need a dozen
//!   hits before the planner avoids an obstacle the LiDAR sees from a few metres.
//!   **Aerial hits add up instead** (unless `aerial_hits_discard_free`): a georeferenced box
//!   is off by the georegistration error (GPS plus attitude, half a metre and more from
//!   15 m) and a detector misses boxes, so single frames disagree at an obstacle's edges
//!   and gaps. Summed, a cell an aerial frame reports (its hit, then the footprint's miss,
//!   +0.445 with the defaults) and one it does not (−0.405) read occupied where about half
//!   the frames that saw it reported it; with the discard every cell hit once reads
//!   occupied until three frames in a row miss it, and the map grows by the spread of the
//!   error at every edge, closing gaps the vehicle could drive through. From the clamped
//!   free belief five such frames mark a cell occupied (2.5 s at 2 Hz); the LiDAR and the
//!   emergency brake see what appears in front of the vehicle sooner.
//! - **LiDAR-occupied is never cleared by aerial "free"**: a LiDAR hit sets
//!   [`LIDAR_OCCUPIED`]; aerial misses skip such cells. Only LiDAR misses (the obstacle is
//!   seen gone from up close) lower them and clear the flag once the cell is no longer
//!   occupied.
//! - **LiDAR-free is not overturned by a single aerial hit**: a cell the LiDAR has seen
//!   free carries [`LIDAR_FREE`], and an aerial hit on it only adds its log-odds, whatever
//!   `aerial_hits_discard_free` says. Without this rule every aerial frame would re-mark the
//!   cells beside a wall that the LiDAR has just cleared, the planning window would flicker
//!   next to the vehicle and the path beside the wall would be "blocked" at the frame rate.
//!   Aerial hits that keep coming (an obstacle that really appeared out of the LiDAR's
//!   view) still win: from the clamped free belief, five frames of hit-and-footprint
//!   evidence mark the cell occupied again, and a LiDAR hit always marks it at once.
//! - **What immobilised the vehicle is held occupied**: the recovery watchdog's blocking
//!   area is the vehicle's own evidence, and the strongest there is. [`Rules::block`] sets
//!   the cell to the upper clamp, sets [`BLOCKED`] and [`LIDAR_OCCUPIED`] and drops
//!   [`LIDAR_FREE`]. While [`BLOCKED`] is set no miss, LiDAR or aerial, changes the cell
//!   (what stopped the cart may be invisible to the LiDAR: soft ground, a low step, a
//!   gap), so it reads occupied; hits still apply. When the hold ends
//!   ([`Rules::release`], driven by the mission map's hold list) the cell keeps its
//!   log-odds and [`LIDAR_OCCUPIED`] and follows the rules above: aerial "free" leaves it,
//!   LiDAR misses lower it (with the default config nine take it from the upper clamp
//!   out of occupied, ten make it free).

use glide_messages::grid::CellState;

use crate::MappingConfig;

/// Flag bit: the cell's occupied belief comes from (or is confirmed by) LiDAR.
pub const LIDAR_OCCUPIED: u8 = 1;
/// Flag bit: the cell's free belief comes from LiDAR (set by a LiDAR miss that leaves it
/// free; cleared by a LiDAR hit, or once aerial hits have made it occupied).
pub const LIDAR_FREE: u8 = 2;

/// Flag bit: the cell lies in a blocking area that is being held (set by [`Rules::block`],
/// cleared by [`Rules::release`]); misses leave such a cell unchanged.
pub const BLOCKED: u8 = 4;

/// Where an observation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A scout's obstacle report or observed area (mid-level, georeferenced from the air).
    Aerial,
    /// The vehicle's own LiDAR window.
    Lidar,
}

/// The thresholds and increments in `f32`, as the tiles store them.
#[derive(Debug, Clone, Copy)]
pub struct Rules {
    hit: f32,
    miss: f32,
    min: f32,
    max: f32,
    occupied_above: f32,
    free_below: f32,
    aerial_discards: bool,
}

impl Rules {
    /// The rules of a config.
    pub fn new(c: &MappingConfig) -> Self {
        Self {
            hit: c.hit_log_odds as f32,
            miss: c.miss_log_odds as f32,
            min: c.min_log_odds as f32,
            max: c.max_log_odds as f32,
            occupied_above: c.occupied_above_log_odds as f32,
            free_below: c.free_below_log_odds as f32,
            aerial_discards: c.aerial_hits_discard_free,
        }
    }

    /// The state a log-odds value reads as.
    pub fn state(&self, l: f32) -> CellState {
        if l > self.occupied_above {
            CellState::Occupied
        } else if l < self.free_below {
            CellState::Free
        } else {
            CellState::Unknown
        }
    }

    /// Apply one observation to a cell's log-odds and flags.
    pub fn observe(&self, log_odds: &mut f32, flags: &mut u8, occupied: bool, source: Source) {
        if occupied {
            if source == Source::Aerial && (!self.aerial_discards || *flags & LIDAR_FREE != 0) {
                *log_odds = (*log_odds + self.hit).min(self.max);
                if *log_odds > self.occupied_above {
                    *flags &= !LIDAR_FREE;
                }
                return;
            }
            *log_odds = (log_odds.max(0.0) + self.hit).min(self.max);
            if source == Source::Lidar {
                *flags |= LIDAR_OCCUPIED;
                *flags &= !LIDAR_FREE;
            }
            return;
        }
        if *flags & BLOCKED != 0 || (source == Source::Aerial && *flags & LIDAR_OCCUPIED != 0) {
            return;
        }
        *log_odds = (*log_odds + self.miss).max(self.min);
        if *log_odds <= self.occupied_above {
            *flags &= !LIDAR_OCCUPIED;
        }
        if source == Source::Lidar && *log_odds < self.free_below {
            *flags |= LIDAR_FREE;
        }
    }

    /// Mark a cell as blocking the vehicle: occupied at the upper clamp, [`BLOCKED`] and
    /// [`LIDAR_OCCUPIED`] set, [`LIDAR_FREE`] cleared.
    pub fn block(&self, log_odds: &mut f32, flags: &mut u8) {
        *log_odds = self.max;
        *flags = (*flags | BLOCKED | LIDAR_OCCUPIED) & !LIDAR_FREE;
    }

    /// End a cell's hold: clear [`BLOCKED`]; its log-odds and other flags stay as they are.
    pub fn release(&self, flags: &mut u8) {
        *flags &= !BLOCKED;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rules() -> Rules {
        Rules::new(&MappingConfig::default())
    }

    #[test]
    fn one_hit_is_occupied_and_survives_two_misses() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        r.observe(&mut l, &mut f, true, Source::Aerial);
        assert_eq!(r.state(l), CellState::Occupied);
        r.observe(&mut l, &mut f, false, Source::Aerial);
        r.observe(&mut l, &mut f, false, Source::Aerial);
        assert_eq!(r.state(l), CellState::Occupied);
        r.observe(&mut l, &mut f, false, Source::Aerial);
        assert_ne!(r.state(l), CellState::Occupied);
        r.observe(&mut l, &mut f, false, Source::Aerial);
        assert_eq!(r.state(l), CellState::Free);
    }

    #[test]
    fn log_odds_stay_clamped() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        for _ in 0..100 {
            r.observe(&mut l, &mut f, false, Source::Aerial);
        }
        assert_eq!(l, -2.0);
        for _ in 0..100 {
            r.observe(&mut l, &mut f, true, Source::Aerial);
        }
        assert_eq!(l, 3.5);
    }

    #[test]
    fn a_lidar_hit_after_long_free_belief_marks_occupied_at_once() {
        let r = rules();
        let (mut l, mut f) = (-2.0, 0);
        r.observe(&mut l, &mut f, true, Source::Lidar);
        assert_eq!(r.state(l), CellState::Occupied);
    }

    /// Aerial frames over a cell from the clamped free belief until it reads occupied.
    fn frames_to_occupied(r: &Rules) -> usize {
        let (mut l, mut f) = (-2.0, 0);
        (1..=20)
            .find(|_| {
                aerial_frame(r, &mut l, &mut f);
                r.state(l) == CellState::Occupied
            })
            .expect("persistent aerial evidence marks the cell")
    }

    #[test]
    fn aerial_hits_add_up_unless_configured_to_discard_free_belief() {
        assert_eq!(frames_to_occupied(&rules()), 5);
        let discard = Rules::new(&MappingConfig { aerial_hits_discard_free: true, ..MappingConfig::default() });
        assert_eq!(frames_to_occupied(&discard), 1);
        // Summed, a cell reported in one frame of three stays out of occupied; one reported
        // in two of three reads occupied.
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        for k in 0..12 {
            if k % 3 == 0 {
                aerial_frame(&r, &mut l, &mut f);
            } else {
                r.observe(&mut l, &mut f, false, Source::Aerial);
            }
        }
        assert_ne!(r.state(l), CellState::Occupied, "{l}");
        let (mut l, mut f) = (0.0, 0);
        for k in 0..12 {
            if k % 3 != 2 {
                aerial_frame(&r, &mut l, &mut f);
            } else {
                r.observe(&mut l, &mut f, false, Source::Aerial);
            }
        }
        assert_eq!(r.state(l), CellState::Occupied, "{l}");
    }

    /// One aerial frame over a cell: the obstacle report's hit, then the footprint's miss.
    fn aerial_frame(r: &Rules, l: &mut f32, f: &mut u8) {
        r.observe(l, f, true, Source::Aerial);
        r.observe(l, f, false, Source::Aerial);
    }

    #[test]
    fn an_aerial_hit_does_not_overturn_lidar_free_but_persistent_ones_do() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        for _ in 0..10 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
        }
        assert_eq!((r.state(l), f & LIDAR_FREE), (CellState::Free, LIDAR_FREE));
        // A georeferenced report shifted onto the cell: it stays free, and the LiDAR's
        // next misses (5 per aerial frame at 10 Hz) take back what the hit added.
        aerial_frame(&r, &mut l, &mut f);
        assert_eq!(r.state(l), CellState::Free);
        r.observe(&mut l, &mut f, false, Source::Lidar);
        r.observe(&mut l, &mut f, false, Source::Lidar);
        assert_eq!(l, -2.0);
        // Out of the LiDAR's view, reports that keep coming win within five frames.
        let frames = (1..=10)
            .find(|_| {
                aerial_frame(&r, &mut l, &mut f);
                r.state(l) == CellState::Occupied
            })
            .expect("persistent aerial evidence marks the cell");
        assert_eq!(frames, 5);
        assert_eq!(f & LIDAR_FREE, 0, "the flag is gone once aerial evidence has won");
    }

    #[test]
    fn a_lidar_hit_overrides_lidar_free_at_once() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        for _ in 0..10 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
        }
        r.observe(&mut l, &mut f, true, Source::Lidar);
        assert_eq!(r.state(l), CellState::Occupied);
        assert_eq!(f, LIDAR_OCCUPIED);
    }

    #[test]
    fn aerial_free_never_clears_lidar_occupied_but_lidar_free_does() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        r.observe(&mut l, &mut f, true, Source::Lidar);
        for _ in 0..50 {
            r.observe(&mut l, &mut f, false, Source::Aerial);
        }
        assert_eq!(r.state(l), CellState::Occupied);
        for _ in 0..4 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
        }
        assert_eq!(r.state(l), CellState::Free);
        assert_eq!(f & LIDAR_OCCUPIED, 0);
    }

    #[test]
    fn a_blocked_cell_ignores_every_miss_until_released() {
        let r = rules();
        let (mut l, mut f) = (0.0, 0);
        for _ in 0..10 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
        }
        r.block(&mut l, &mut f);
        assert_eq!((l, f), (3.5, BLOCKED | LIDAR_OCCUPIED));
        for _ in 0..100 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
            r.observe(&mut l, &mut f, false, Source::Aerial);
        }
        assert_eq!((l, r.state(l)), (3.5, CellState::Occupied));
        // Hits still apply (here: already at the clamp).
        r.observe(&mut l, &mut f, true, Source::Aerial);
        r.observe(&mut l, &mut f, true, Source::Lidar);
        assert_eq!((l, f), (3.5, BLOCKED | LIDAR_OCCUPIED));
        r.release(&mut f);
        assert_eq!((r.state(l), f), (CellState::Occupied, LIDAR_OCCUPIED));
        // Released, it is the vehicle's own obstacle evidence: aerial free leaves it ...
        for _ in 0..50 {
            r.observe(&mut l, &mut f, false, Source::Aerial);
        }
        assert_eq!(r.state(l), CellState::Occupied);
        // ... and LiDAR misses clear it: nine leave occupied, ten read free.
        for _ in 0..9 {
            r.observe(&mut l, &mut f, false, Source::Lidar);
        }
        assert_eq!((r.state(l), f), (CellState::Unknown, 0));
        r.observe(&mut l, &mut f, false, Source::Lidar);
        assert_eq!((r.state(l), f), (CellState::Free, LIDAR_FREE));
    }
}
