//! Where a trial's time goes: each vehicle-model step counted in the first bucket that
//! applies, so the buckets add up to the trial's duration.

use glide_messages::local::PlanStatus;
use glide_tracking::SpeedLimit;
use serde::{Deserialize, Serialize};

/// Below this the vehicle counts as stopped, m/s.
const STOPPED_MPS: f64 = 0.1;

/// A trial's (or a cell's) time by what held the vehicle back, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TimeUse {
    /// The recovery core owned the vehicle (stop, back-off).
    pub recovery_s: f64,
    /// No plan to follow (none yet, no path, nothing to do).
    pub no_plan_s: f64,
    /// Slower than 0.1 m/s with a plan (starting, waiting for the scout at the departure
    /// check, holding after arrival or off the path).
    pub stopped_s: f64,
    /// Speed capped so the steering's slew keeps up.
    pub steering_cap_s: f64,
    /// Speed capped for the curvature ahead.
    pub curvature_cap_s: f64,
    /// Slowing toward the plan's end.
    pub goal_approach_s: f64,
    /// At the cruise speed (or accelerating toward it).
    pub cruise_s: f64,
}

impl TimeUse {
    /// Count `dt_s` of a step: the recovery core's state, the plan's status, the vehicle's
    /// speed and what set tracking's speed.
    pub fn add(&mut self, dt_s: f64, recovering: bool, plan: Option<PlanStatus>, speed_mps: f64, limit: SpeedLimit) {
        let following = matches!(plan, Some(PlanStatus::ReachesGoal | PlanStatus::ReachesProxyGoal));
        let bucket = if recovering {
            &mut self.recovery_s
        } else if !following {
            &mut self.no_plan_s
        } else if speed_mps.abs() < STOPPED_MPS || limit == SpeedLimit::Holding {
            &mut self.stopped_s
        } else {
            match limit {
                SpeedLimit::Steering => &mut self.steering_cap_s,
                SpeedLimit::Curvature => &mut self.curvature_cap_s,
                SpeedLimit::GoalApproach => &mut self.goal_approach_s,
                SpeedLimit::Cruise | SpeedLimit::Holding => &mut self.cruise_s,
            }
        };
        *bucket += dt_s;
    }

    /// Every bucket added.
    pub fn total_s(&self) -> f64 {
        self.recovery_s
            + self.no_plan_s
            + self.stopped_s
            + self.steering_cap_s
            + self.curvature_cap_s
            + self.goal_approach_s
            + self.cruise_s
    }

    /// The sum of two, bucket by bucket.
    pub fn plus(&self, o: &TimeUse) -> TimeUse {
        TimeUse {
            recovery_s: self.recovery_s + o.recovery_s,
            no_plan_s: self.no_plan_s + o.no_plan_s,
            stopped_s: self.stopped_s + o.stopped_s,
            steering_cap_s: self.steering_cap_s + o.steering_cap_s,
            curvature_cap_s: self.curvature_cap_s + o.curvature_cap_s,
            goal_approach_s: self.goal_approach_s + o.goal_approach_s,
            cruise_s: self.cruise_s + o.cruise_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_step_lands_in_the_first_bucket_that_applies() {
        let mut t = TimeUse::default();
        let following = Some(PlanStatus::ReachesGoal);
        t.add(1.0, true, following, 1.0, SpeedLimit::Cruise);
        t.add(2.0, false, Some(PlanStatus::NoPath), 1.0, SpeedLimit::Cruise);
        t.add(3.0, false, following, 0.05, SpeedLimit::Steering);
        t.add(4.0, false, following, 1.0, SpeedLimit::Steering);
        t.add(5.0, false, following, 1.0, SpeedLimit::Curvature);
        t.add(6.0, false, following, 1.0, SpeedLimit::GoalApproach);
        t.add(7.0, false, following, 2.0, SpeedLimit::Cruise);
        let want = [
            t.recovery_s,
            t.no_plan_s,
            t.stopped_s,
            t.steering_cap_s,
            t.curvature_cap_s,
            t.goal_approach_s,
            t.cruise_s,
        ];
        assert_eq!(want, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(t.total_s(), 28.0);
        assert_eq!(t.plus(&t).total_s(), 56.0);
    }
}
