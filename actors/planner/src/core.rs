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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Since when the current target has had no path on windows enclosing the area.
    no_path_since_us: Option<u64>,
}

/// What a [`PlannerCore`] knows between inputs: the latest window, pose and target, the
/// current plan, and since when its target has had no path. Everything else it holds is
/// fixed by its config (the lattice, the replan rule) or rebuilt by every search (the
/// distance field, the search buffers), so a fresh core of the same config given this state
/// ([`PlannerCore::restore`]) plans what the original would have.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlannerState {
    grid: Option<GridUpdate>,
    pose: Option<Pose2>,
    target: Option<Point2>,
    plan: Option<Plan>,
    no_path_since_us: Option<u64>,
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
            no_path_since_us: None,
        }
    }

    /// What the core knows so far (see [`PlannerState`]).
    pub fn snapshot(&self) -> PlannerState {
        PlannerState {
            grid: self.grid.clone(),
            pose: self.pose,
            target: self.target,
            plan: self.plan.clone(),
            no_path_since_us: self.no_path_since_us,
        }
    }

    /// Take up `state` in place of what the core knows; its config stays its own.
    pub fn restore(&mut self, state: PlannerState) {
        self.grid = state.grid;
        self.pose = state.pose;
        self.target = state.target;
        self.plan = state.plan;
        self.no_path_since_us = state.no_path_since_us;
    }

    /// Take `input`; when the replan rule says so, plan and return the new plan, numbered
    /// `seq` and stamped `stamp_us` (the caller's clock and counter, so numbers keep rising
    /// across restarts of whoever hosts the core).
    ///
    /// While the current plan is `NoPath`, windows and poses plan again at most every
    /// `no_path_replan_s`; once it is `Unreachable`, only a new target (or recovery's
    /// request) plans again.
    pub fn on(&mut self, input: PlannerInput, seq: u64, stamp_us: u64) -> Option<Plan> {
        let forced = matches!(input, PlannerInput::Target(_) | PlannerInput::Replan);
        let reason = match input {
            PlannerInput::Map(update) => {
                let change = update.change;
                let grid = self.grid.insert(update);
                match (self.pose, self.target) {
                    (Some(pose), Some(_)) => {
                        let view = GridView { geometry: grid.geometry, cells: &grid.cells };
                        self.rule.on_map_change(self.plan.as_ref(), pose, &change, &view).or_else(|| {
                            let plan = self.plan.as_ref()?;
                            closer_goal(&self.planner, plan, &view).then_some(ReplanReason::CloserGoal)
                        })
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
                if changed {
                    self.no_path_since_us = None;
                }
                changed.then(|| self.rule.on_victim_added())
            }
            PlannerInput::Replan => self.target.map(|_| ReplanReason::Recovery),
        };
        let reason = reason.filter(|_| forced || self.replan_allowed(stamp_us));
        reason.and_then(|r| self.replan(r, seq, stamp_us))
    }

    /// Whether a window or a pose may plan again: always after a path; at most every
    /// `no_path_replan_s` after `NoPath`; never after `Unreachable`.
    fn replan_allowed(&self, now_us: u64) -> bool {
        match &self.plan {
            Some(p) if p.status == PlanStatus::NoPath => {
                let every_us = (self.planner.config().no_path_replan_s * 1e6) as u64;
                now_us.saturating_sub(p.stamp_us) >= every_us
            }
            Some(p) => p.status != PlanStatus::Unreachable,
            None => true,
        }
    }

    fn replan(&mut self, reason: ReplanReason, seq: u64, stamp_us: u64) -> Option<Plan> {
        let (Some(grid), Some(pose)) = (&self.grid, self.pose) else {
            return None;
        };
        let plan = match self.target {
            None => {
                let here = pose.position();
                Plan { seq, stamp_us, target: here, goal: here, status: PlanStatus::Idle, poses: Vec::new() }
            }
            Some(victim) => {
                let view = GridView { geometry: grid.geometry, cells: &grid.cells };
                let (mut plan, stats) = self.planner.plan_to_victim(&view, pose, victim, seq, stamp_us);
                if plan.status == PlanStatus::NoPath && stats.disconnected && grid.encloses_area {
                    let since = *self.no_path_since_us.get_or_insert(stamp_us);
                    let after_us = (self.planner.config().unreachable_after_s * 1e6) as u64;
                    if stamp_us.saturating_sub(since) >= after_us {
                        plan.status = PlanStatus::Unreachable;
                        tracing::warn!(
                            x = victim.x,
                            y = victim.y,
                            no_path_s = stamp_us.saturating_sub(since) as f64 * 1e-6,
                            "victim unreachable: no path inside the operating area"
                        );
                    }
                } else {
                    self.no_path_since_us = None;
                }
                tracing::debug!(?reason, status = ?plan.status, expansions = stats.expansions, "replanned");
                plan
            }
        };
        self.plan = Some(plan.clone());
        Some(plan)
    }
}

/// Whether `plan` ends at a stand-in for its victim (the victim lies in an obstacle's
/// margin) and `view` now allows a goal more than a cell closer to the victim.
fn closer_goal(planner: &Planner, plan: &Plan, view: &GridView<'_>) -> bool {
    if plan.status != PlanStatus::ReachesGoal || plan.goal == plan.target {
        return false;
    }
    let now = plan.goal.distance(plan.target);
    planner.relocate_goal(view, plan.target).is_some_and(|g| g.distance(plan.target) + view.geometry.resolution_m < now)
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

    /// The plan number last taken (0 before the first).
    pub fn last_seq(&self) -> u64 {
        self.next_seq
    }

    /// Give back `seq`, the number last taken, when no core answered for it (the isolated
    /// child died during the call): the numbers stay one per input a core handled, as the
    /// lock-step flow counts them.
    pub fn give_back_seq(&mut self, seq: u64) {
        if seq == self.next_seq {
            self.next_seq -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glide_mapping::{Mapper, MappingConfig};

    use super::*;

    #[test]
    fn a_plan_number_given_back_is_taken_again_and_only_the_last_one() {
        let mut latest = LatestInputs::default();
        assert_eq!((latest.take_seq(), latest.take_seq()), (1, 2));
        latest.give_back_seq(2);
        assert_eq!(latest.take_seq(), 2, "no core answered for 2: the next input takes it");
        latest.give_back_seq(1);
        assert_eq!(latest.take_seq(), 3, "only the number last taken can be given back");
    }

    fn window() -> GridUpdate {
        let mut mapper = Mapper::new(MappingConfig::default(), &UgvParams::default());
        let change = mapper.refresh(Point2::default()).unwrap();
        let v = mapper.view();
        GridUpdate { geometry: v.geometry, cells: Arc::from(v.cells), change, encloses_area: false }
    }

    /// A 20 m x 20 m area, all of it in a 50 m window, cut in two by a wall at y = 10.
    fn cut_area(encloses: bool) -> GridUpdate {
        use glide_mapping::evidence::Source;
        use glide_messages::Area;
        let cfg = MappingConfig { window_width_cells: 100, window_height_cells: 100, ..MappingConfig::default() };
        let mut mapper = Mapper::new(cfg, &UgvParams::default());
        mapper.set_area(Some(Area::rectangle(Point2::new(0.0, 0.0), Point2::new(20.0, 20.0)).unwrap()));
        let wall = [Point2::new(-1.0, 9.5), Point2::new(21.0, 9.5), Point2::new(21.0, 10.5), Point2::new(-1.0, 10.5)];
        mapper.map_mut().add_obstacle_polygon(&wall, Source::Aerial).unwrap();
        let change = mapper.refresh(Point2::new(10.0, 15.0)).unwrap();
        let v = mapper.view();
        assert!(mapper.window().encloses_area());
        GridUpdate { geometry: v.geometry, cells: Arc::from(v.cells), change, encloses_area: encloses }
    }

    /// Feed `grid`, then a pose every 100 ms for 8 s; the plans made, with their times.
    fn no_path_run(grid: GridUpdate) -> Vec<(u64, PlanStatus)> {
        let mut core = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
        let mut plans = Vec::new();
        let _ = core.on(PlannerInput::Map(grid.clone()), 1, 0);
        let _ = core.on(PlannerInput::Pose(Pose2::new(10.0, 15.0, 0.0)), 2, 0);
        plans.extend(core.on(PlannerInput::Target(Some(Point2::new(10.0, 5.0))), 3, 0).map(|p| (0, p.status)));
        for k in 1..=80u64 {
            let t = k * 100_000;
            let input = if k % 2 == 0 {
                PlannerInput::Map(grid.clone())
            } else {
                PlannerInput::Pose(Pose2::new(10.0, 15.0, 0.0))
            };
            plans.extend(core.on(input, 3 + k, t).map(|p| (t, p.status)));
        }
        plans
    }

    #[test]
    fn while_no_path_exists_it_plans_once_a_second_and_gives_up_on_an_enclosing_window() {
        let plans = no_path_run(cut_area(true));
        assert_eq!(plans[0], (0, PlanStatus::NoPath));
        assert!(plans.windows(2).all(|w| w[1].0 - w[0].0 >= 1_000_000), "at most once a second: {plans:?}");
        let given_up: Vec<_> = plans.iter().filter(|p| p.1 == PlanStatus::Unreachable).collect();
        assert_eq!(given_up.len(), 1, "reported once, then no more plans: {plans:?}");
        assert_eq!(plans.last().unwrap(), &(5_000_000, PlanStatus::Unreachable));
        // The same map on a window that does not cover the whole area: more of the map may
        // open a way, so it keeps trying, once a second.
        let plans = no_path_run(cut_area(false));
        assert!(plans.iter().all(|p| p.1 == PlanStatus::NoPath) && plans.len() == 9, "{plans:?}");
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
