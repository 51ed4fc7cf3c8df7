//! Consensus: a victim is reported only once enough detections agree on where it is (the
//! paper's three hits within a metre). Each candidate is the running mean of the ground
//! points associated with it; a candidate not seen for a while is forgotten, a reported one
//! is kept for the mission so the same victim is not reported twice.

use glide_messages::geometry::Point2;
use serde::{Deserialize, Serialize};

/// One candidate victim.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Mean of the associated ground points, ENU metres.
    pub position: Point2,
    /// Detections associated with it.
    pub hits: u16,
    /// Best detector score among them.
    pub confidence: f32,
    /// Largest uncertainty radius among them, metres.
    pub uncertainty_m: f64,
    /// When it was last seen, microseconds.
    pub last_seen_us: u64,
    /// Whether it has been reported.
    pub reported: bool,
}

/// What one ground point did to the candidates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hit {
    /// It started or joined a candidate that has not reached the hit count yet.
    Pending,
    /// Its candidate just reached the hit count: report it.
    Confirmed(Candidate),
    /// Its candidate had been reported already.
    Known,
}

/// The candidates of one vehicle.
#[derive(Debug, Clone)]
pub struct Consensus {
    radius_m: f64,
    hits: u16,
    expire_us: u64,
    candidates: Vec<Candidate>,
}

impl Consensus {
    /// Candidates join points within `radius_m`, are confirmed at `hits`, and are forgotten
    /// `expire_s` after they were last seen unless confirmed.
    pub fn new(radius_m: f64, hits: u16, expire_s: f64) -> Self {
        Self { radius_m, hits: hits.max(1), expire_us: (expire_s * 1e6) as u64, candidates: Vec::new() }
    }

    /// The candidates, reported or not.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// Take up `candidates` in place of the ones held (a recorded state); the settings stay.
    pub fn restore(&mut self, candidates: Vec<Candidate>) {
        self.candidates = candidates;
    }

    /// A detection at `point` at time `now_us`.
    pub fn add(&mut self, point: Point2, confidence: f32, uncertainty_m: f64, now_us: u64) -> Hit {
        let expire = self.expire_us;
        self.candidates.retain(|c| c.reported || now_us.saturating_sub(c.last_seen_us) <= expire);
        let nearest = self
            .candidates
            .iter_mut()
            .map(|c| (c.position.distance(point), c))
            .filter(|(d, _)| *d <= self.radius_m)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, c)| c);
        let Some(c) = nearest else {
            self.candidates.push(Candidate {
                position: point,
                hits: 1,
                confidence,
                uncertainty_m,
                last_seen_us: now_us,
                reported: self.hits == 1,
            });
            let c = *self.candidates.last().expect("just pushed");
            return if c.reported { Hit::Confirmed(c) } else { Hit::Pending };
        };
        let n = f64::from(c.hits);
        c.position = Point2::new((c.position.x * n + point.x) / (n + 1.0), (c.position.y * n + point.y) / (n + 1.0));
        c.hits = c.hits.saturating_add(1);
        c.confidence = c.confidence.max(confidence);
        c.uncertainty_m = c.uncertainty_m.max(uncertainty_m);
        c.last_seen_us = now_us;
        if c.reported {
            Hit::Known
        } else if c.hits >= self.hits {
            c.reported = true;
            Hit::Confirmed(*c)
        } else {
            Hit::Pending
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64) -> Point2 {
        Point2::new(x, 0.0)
    }

    #[test]
    fn three_hits_within_a_metre_confirm_once() {
        let mut c = Consensus::new(1.0, 3, 10.0);
        assert_eq!(c.add(p(0.0), 0.5, 0.3, 0), Hit::Pending);
        assert_eq!(c.add(p(0.5), 0.7, 0.3, 1), Hit::Pending, "two hits emit nothing");
        let Hit::Confirmed(v) = c.add(p(0.9), 0.6, 0.4, 2) else { panic!("the third hit confirms") };
        assert!((v.position.x - 1.4 / 3.0).abs() < 1e-12 && v.hits == 3 && v.confidence == 0.7);
        assert_eq!(v.uncertainty_m, 0.4);
        assert_eq!(c.add(p(0.4), 0.9, 0.3, 3), Hit::Known, "a reported victim is not reported again");
    }

    #[test]
    fn three_hits_spread_over_three_metres_confirm_nothing() {
        let mut c = Consensus::new(1.0, 3, 10.0);
        for x in [0.0, 1.5, 3.0] {
            assert_eq!(c.add(p(x), 0.9, 0.3, 0), Hit::Pending);
        }
        assert_eq!(c.candidates().len(), 3);
    }

    #[test]
    fn unconfirmed_candidates_expire() {
        let mut c = Consensus::new(1.0, 3, 10.0);
        c.add(p(0.0), 0.9, 0.3, 0);
        c.add(p(0.1), 0.9, 0.3, 1_000_000);
        // 11 s later the pending candidate is gone: this is a first hit again.
        assert_eq!(c.add(p(0.2), 0.9, 0.3, 12_000_000), Hit::Pending);
        assert_eq!(c.candidates().len(), 1);
        assert_eq!(c.candidates()[0].hits, 1);
    }
}
