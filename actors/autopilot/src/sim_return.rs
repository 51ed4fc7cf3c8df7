//! The simulated PX4's AUTO.RTL and AUTO.LAND, as targets for the simulator's airframe.
//!
//! Return to launch, as PX4 flies it on a multirotor (RTL_TYPE 0, no rally points): climb
//! straight up to the return altitude (`RTL_RETURN_ALT` above home) if lower, else keep the
//! altitude; fly to home at it; descend onto home; once on the ground for
//! `COM_DISARM_LAND` seconds, disarm. Land: descend where it is, then the same. Home is
//! the take-off point (the local origin; PX4 sets it at arming, where the simulated vehicle
//! stands). `RTL_DESCEND_ALT`, `RTL_LAND_DELAY`, the cone and precision landing are not
//! modelled: the descent starts over home at once.

use nalgebra::Vector3;

/// Height above the ground below which the vehicle counts as landed, metres.
const LANDED_M: f64 = 0.3;
/// Height within which the climb counts as done, metres.
const ALTITUDE_ACCEPTANCE_M: f64 = 1.0;
/// PX4's COM_DISARM_LAND: on the ground this long, it disarms, microseconds.
const DISARM_AFTER_LAND_US: u64 = 2_000_000;

/// Where the return or landing is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReturnPhase {
    /// Climbing to the return altitude.
    Climb,
    /// Flying to home at the return altitude.
    Transit,
    /// Descending (over home, or where it is in AUTO.LAND).
    Descend,
    /// On the ground (disarmed after COM_DISARM_LAND).
    Landed,
}

/// One return to launch or landing in progress.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SimReturn {
    /// Where it lands (x, y) and the ground height there (z), fleet ENU.
    land_at: Vector3<f64>,
    /// The altitude it climbs to and transits at, fleet ENU z.
    cruise_z: f64,
    /// Where it began (the climb is straight up from there).
    from: Vector3<f64>,
    phase: ReturnPhase,
    acceptance_m: f64,
    landed_since_us: Option<u64>,
}

impl SimReturn {
    /// Return from `at` to `home` (on the ground), climbing to `return_altitude_m` above it
    /// first if lower; `acceptance_m`: how close to home the transit ends.
    pub(crate) fn to_launch(at: Vector3<f64>, home: Vector3<f64>, return_altitude_m: f64, acceptance_m: f64) -> Self {
        let cruise_z = at.z.max(home.z + return_altitude_m);
        let mut r =
            Self { land_at: home, cruise_z, from: at, phase: ReturnPhase::Climb, acceptance_m, landed_since_us: None };
        r.advance(at);
        r
    }

    /// Land where it is (`at`), on ground at height `ground_z`.
    pub(crate) fn land_here(at: Vector3<f64>, ground_z: f64) -> Self {
        let mut r = Self {
            land_at: Vector3::new(at.x, at.y, ground_z),
            cruise_z: at.z,
            from: at,
            phase: ReturnPhase::Descend,
            acceptance_m: 0.0,
            landed_since_us: None,
        };
        r.advance(at);
        r
    }

    /// Where it is.
    pub(crate) fn phase(&self) -> ReturnPhase {
        self.phase
    }

    /// Where the airframe should fly now, fleet ENU.
    pub(crate) fn target_enu_m(&self) -> Vector3<f64> {
        match self.phase {
            ReturnPhase::Climb => Vector3::new(self.from.x, self.from.y, self.cruise_z),
            ReturnPhase::Transit => Vector3::new(self.land_at.x, self.land_at.y, self.cruise_z),
            ReturnPhase::Descend | ReturnPhase::Landed => self.land_at,
        }
    }

    /// The vehicle is at `at`: move on past every phase it has finished.
    pub(crate) fn advance(&mut self, at: Vector3<f64>) {
        loop {
            let next = match self.phase {
                ReturnPhase::Climb if at.z >= self.cruise_z - ALTITUDE_ACCEPTANCE_M => ReturnPhase::Transit,
                ReturnPhase::Transit if (self.land_at.x - at.x).hypot(self.land_at.y - at.y) <= self.acceptance_m => {
                    ReturnPhase::Descend
                }
                ReturnPhase::Descend if at.z - self.land_at.z <= LANDED_M => ReturnPhase::Landed,
                _ => return,
            };
            self.phase = next;
        }
    }

    /// Time passes: `true` once it has been on the ground for COM_DISARM_LAND (disarm).
    pub(crate) fn disarm_due(&mut self, now_us: u64) -> bool {
        if self.phase != ReturnPhase::Landed {
            return false;
        }
        let since = *self.landed_since_us.get_or_insert(now_us);
        now_us.saturating_sub(since) >= DISARM_AFTER_LAND_US
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_it_climbs_first_high_it_keeps_its_altitude() {
        let home = Vector3::new(0.0, 0.0, 1.0);
        let low = SimReturn::to_launch(Vector3::new(50.0, 0.0, 6.0), home, 15.0, 2.0);
        assert_eq!((low.phase(), low.target_enu_m()), (ReturnPhase::Climb, Vector3::new(50.0, 0.0, 16.0)));
        let high = SimReturn::to_launch(Vector3::new(50.0, 0.0, 30.0), home, 15.0, 2.0);
        assert_eq!((high.phase(), high.target_enu_m()), (ReturnPhase::Transit, Vector3::new(0.0, 0.0, 30.0)));
        let mut r = high;
        r.advance(Vector3::new(1.0, 1.0, 30.0));
        assert_eq!((r.phase(), r.target_enu_m()), (ReturnPhase::Descend, home));
        assert!(!r.disarm_due(0));
        r.advance(Vector3::new(1.0, 1.0, 1.1));
        assert_eq!(r.phase(), ReturnPhase::Landed);
        assert!(!r.disarm_due(10_000_000) && !r.disarm_due(11_999_999) && r.disarm_due(12_000_000));
    }
}
