//! The planner actor's decisions without the actor: the latest window, pose and target,
//! the replan rule and the search. The shell ([`crate::actor`]) calls it in-process, or a
//! child process hosts it (`isolation = "process"`, [`crate::isolated`]) and the shell
//! forwards every input to it.

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::GridView;
use glide_messages::local::GridUpdate;
use glide_messages::local::{Plan, PlanStatus};
use glide_params::UgvParams;

use crate::{Planner, PlannerConfig, ReplanReason, ReplanRule};

/// One input of the planner.
#[derive(Debug, Clone, PartialEq)]
pub enum PlannerInput {
    /// A new planning window from mapping.
    Map(GridUpdate),
    /// The vehicle's pose (body centre).
    Pose(Pose2),
    /// The victim to drive to next; `None` when there is none.
    Target(Option<Point2>),
    /// Recovery is done: plan again from where the vehicle now stands.
    Replan,
}

/// The latest window, pose and target, and the plan they led to.
#[derive(Debug, Clone)]
pub struct PlannerCore {
    planner: Planner,
    rule: ReplanRule,
    grid: Option<GridUpdate>,
    pose: Option<Pose2>,
    target: Option<Point2>,
    plan: Option<Plan>,
}

impl PlannerCore {
    /// A core with nothing known yet.
    pub fn new(config: PlannerConfig, ugv: &UgvParams) -> Self {
        Self {
            rule: ReplanRule::new(&config),
            planner: Planner::new(config, ugv),
            grid: None,
            pose: None,
            target: None,
            plan: None,
        }
    }

    /// Take `input`; when the replan rule says so, plan and return the new plan, numbered
    /// `seq` and stamped `stamp_us` (the caller's clock and counter, so numbers keep rising
    /// across restarts of whoever hosts the core).
    pub fn on(&mut self, input: PlannerInput, seq: u64, stamp_us: u64) -> Option<Plan> {
        let reason = match input {
            PlannerInput::Map(update) => {
                let change = update.change;
                let grid = self.grid.insert(update);
                match (self.pose, self.target) {
                    (Some(pose), Some(_)) => {
                        let view = GridView { geometry: grid.geometry, cells: &grid.cells };
                        self.rule.on_map_change(self.plan.as_ref(), pose, &change, &view)
                    }
                    _ => None,
                }
            }
            PlannerInput::Pose(p) => {
                let first = self.pose.replace(p).is_none();
                match self.target {
                    Some(_) if first => Some(ReplanReason::NoPlan),
                    Some(_) => self.rule.on_pose(self.plan.as_ref(), p),
                    None => None,
                }
            }
            PlannerInput::Target(t) => {
                let changed = t != self.target;
                self.target = t;
                changed.then(|| self.rule.on_victim_added())
            }
            PlannerInput::Replan => self.target.map(|_| ReplanReason::Recovery),
        };
        reason.and_then(|r| self.replan(r, seq, stamp_us))
    }

    fn replan(&mut self, reason: ReplanReason, seq: u64, stamp_us: u64) -> Option<Plan> {
        let (Some(grid), Some(pose)) = (&self.grid, self.pose) else {
            return None;
        };
        let plan = match self.target {
            None => Plan { seq, stamp_us, goal: pose.position(), status: PlanStatus::Idle, poses: Vec::new() },
            Some(victim) => {
                let view = GridView { geometry: grid.geometry, cells: &grid.cells };
                let (plan, stats) = self.planner.plan_to_victim(&view, pose, victim, seq, stamp_us);
                tracing::debug!(?reason, status = ?plan.status, expansions = stats.expansions, "replanned");
                plan
            }
        };
        self.plan = Some(plan.clone());
        Some(plan)
    }
}

/// The inputs a new incarnation of the planner starts from: the latest of each, kept by the
/// shell outside any incarnation so a restarted planner (or its restarted process) resumes
/// the mission at once instead of waiting for the next target, plus the plan counter.
#[derive(Debug, Clone, Default)]
pub struct LatestInputs {
    grid: Option<GridUpdate>,
    pose: Option<Pose2>,
    target: Option<Option<Point2>>,
    next_seq: u64,
}

impl LatestInputs {
    /// Remember `input` as the latest of its kind.
    pub fn record(&mut self, input: &PlannerInput) {
        match input {
            PlannerInput::Map(g) => self.grid = Some(g.clone()),
            PlannerInput::Pose(p) => self.pose = Some(*p),
            PlannerInput::Target(t) => self.target = Some(*t),
            // A one-off request, not state to resume from.
            PlannerInput::Replan => {}
        }
    }

    /// The inputs to replay, in the order a fresh core needs them (window, pose, target).
    pub fn replay(&self) -> Vec<PlannerInput> {
        let grid = self.grid.clone().map(PlannerInput::Map);
        let pose = self.pose.map(PlannerInput::Pose);
        let target = self.target.map(PlannerInput::Target);
        grid.into_iter().chain(pose).chain(target).collect()
    }

    /// The next plan number (1 first; rises across restarts).
    pub fn take_seq(&mut self) -> u64 {
        self.next_seq += 1;
        self.next_seq
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glide_mapping::{Mapper, MappingConfig};

    use super::*;

    fn window() -> GridUpdate {
        let mut mapper = Mapper::new(MappingConfig::default(), &UgvParams::default());
        let change = mapper.refresh(Point2::default()).unwrap();
        let v = mapper.view();
        GridUpdate { geometry: v.geometry, cells: Arc::from(v.cells), change }
    }

    #[test]
    fn a_replayed_core_plans_as_the_original_did() {
        let mut latest = LatestInputs::default();
        let mut core = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
        let inputs = [
            PlannerInput::Map(window()),
            PlannerInput::Pose(Pose2::default()),
            PlannerInput::Target(Some(Point2::new(30.0, 0.0))),
        ];
        let mut plans = Vec::new();
        for input in inputs {
            latest.record(&input);
            let seq = latest.take_seq();
            plans.extend(core.on(input, seq, 7));
        }
        assert_eq!(plans.len(), 1, "the first plan waits for window, pose and target");
        assert_eq!(plans[0].status, PlanStatus::ReachesGoal);

        let mut fresh = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
        let replayed: Vec<Plan> =
            latest.replay().into_iter().filter_map(|i| fresh.on(i, latest.take_seq(), 7)).collect();
        assert_eq!(replayed.len(), 1);
        assert_eq!(replayed[0].poses, plans[0].poses);
        assert!(replayed[0].seq > plans[0].seq, "numbers keep rising across restarts");
    }

    #[test]
    fn recovery_asks_for_a_plan_only_when_there_is_somewhere_to_go() {
        let mut core = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
        assert_eq!(core.on(PlannerInput::Map(window()), 1, 0), None);
        assert_eq!(core.on(PlannerInput::Pose(Pose2::default()), 2, 0), None);
        assert_eq!(core.on(PlannerInput::Replan, 3, 0), None, "no target: nothing to plan");
        assert!(core.on(PlannerInput::Target(Some(Point2::new(20.0, 0.0))), 4, 0).is_some());
        let again = core.on(PlannerInput::Replan, 5, 0).expect("a forced replan");
        assert_eq!((again.seq, again.status), (5, PlanStatus::ReachesGoal));
        let mut latest = LatestInputs::default();
        latest.record(&PlannerInput::Replan);
        assert!(latest.replay().is_empty(), "a one-off request is not replayed");
    }
}
