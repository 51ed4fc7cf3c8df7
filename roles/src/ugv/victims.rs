//! The victims the fleet has reported, one entry per victim.

use glide_messages::wire::VictimDetection;
use glide_messages::Point2;

/// A detection this close (metres) to a known victim, or within its own uncertainty radius,
/// is the same victim (the goal-searching UAV already requires three hits within 1 m before
/// it reports, so one report is one victim).
pub const SAME_VICTIM_M: f64 = 1.0;

/// The victims known so far, in the order they were first reported.
#[derive(Debug, Default, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VictimList {
    victims: Vec<Point2>,
}

impl VictimList {
    /// Add a victim at `position`, unless one lies within `radius_m` (at least
    /// [`SAME_VICTIM_M`]); `true` when it is new.
    pub fn add(&mut self, position: Point2, radius_m: f64) -> bool {
        let radius = SAME_VICTIM_M.max(radius_m);
        if !position.is_finite() || self.victims.iter().any(|v| v.distance(position) <= radius) {
            return false;
        }
        self.victims.push(position);
        true
    }

    /// Add a fleet detection; `true` when it is a new victim.
    pub fn add_detection(&mut self, d: &VictimDetection) -> bool {
        self.add(d.position, f64::from(d.uncertainty_m))
    }

    /// Every victim so far.
    pub fn all(&self) -> &[Point2] {
        &self.victims
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_reports_are_one_victim_and_bad_positions_none() {
        let mut list = VictimList::default();
        assert!(list.add(Point2::new(10.0, 10.0), 0.0));
        assert!(!list.add(Point2::new(10.6, 10.0), 0.0), "within 1 m");
        assert!(!list.add(Point2::new(12.5, 10.0), 3.0), "within its own uncertainty");
        assert!(list.add(Point2::new(12.5, 10.0), 0.5));
        assert!(!list.add(Point2::new(f64::NAN, 0.0), 0.0));
        assert_eq!(list.all().len(), 2);
    }
}
