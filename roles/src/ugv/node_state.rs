//! One core's part of the flow's state ([`NodeState`]): what a live vehicle's actor shell
//! records as its node's keyframe, and what a replay takes up for that node alone.

use glide_emergency_brake::EmergencyBrakeState;
use glide_mapping::MapperState;
use glide_ordering::node::OrderingState;
use glide_planner::core::PlannerState;
use glide_recovery::node::RecoveryState;
use glide_scout_tasking::node::ScoutTaskingState;
use glide_tracking::node::TrackingState;

use super::{UgvFlowState, UgvNode};

/// The state of one core of the UGV's flow (a sink has none to keep).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum NodeState {
    /// Mapping's (map and window).
    Mapping(MapperState),
    /// The planner's, with the plan number last taken.
    Planner {
        /// The core's.
        state: PlannerState,
        /// The plan number last taken.
        plan_seq: u64,
    },
    /// Ordering's.
    Ordering(OrderingState),
    /// Scout tasking's.
    ScoutTasking(ScoutTaskingState),
    /// Tracking's.
    Tracking(TrackingState),
    /// Recovery's.
    Recovery(RecoveryState),
    /// The emergency brake's.
    EmergencyBrake(EmergencyBrakeState),
}

impl NodeState {
    /// The node whose state this is.
    pub fn node(&self) -> UgvNode {
        match self {
            NodeState::Mapping(_) => UgvNode::Mapping,
            NodeState::Planner { .. } => UgvNode::Planner,
            NodeState::Ordering(_) => UgvNode::Ordering,
            NodeState::ScoutTasking(_) => UgvNode::ScoutTasking,
            NodeState::Tracking(_) => UgvNode::Tracking,
            NodeState::Recovery(_) => UgvNode::Recovery,
            NodeState::EmergencyBrake(_) => UgvNode::EmergencyBrake,
        }
    }
}

impl UgvFlowState {
    /// `node`'s part of the state: `None` for a sink, and for scout tasking in a flow that
    /// tasks no scout.
    pub fn node(&self, node: UgvNode) -> Option<NodeState> {
        Some(match node {
            UgvNode::Mapping => NodeState::Mapping(self.mapping.clone()),
            UgvNode::Planner => NodeState::Planner { state: self.planner.clone(), plan_seq: self.plan_seq },
            UgvNode::Ordering => NodeState::Ordering(self.ordering.clone()),
            UgvNode::ScoutTasking => NodeState::ScoutTasking(self.scout_tasking.clone()?),
            UgvNode::Tracking => NodeState::Tracking(self.tracking.clone()),
            UgvNode::Recovery => NodeState::Recovery(self.recovery.clone()),
            UgvNode::EmergencyBrake => NodeState::EmergencyBrake(self.emergency_brake.clone()),
            UgvNode::DriveByWire | UgvNode::GridService | UgvNode::Progress | UgvNode::Link => return None,
        })
    }

    /// Put `state` in place of its node's part; the other nodes' parts stay.
    pub fn set_node(&mut self, state: NodeState) {
        match state {
            NodeState::Mapping(s) => self.mapping = s,
            NodeState::Planner { state, plan_seq } => (self.planner, self.plan_seq) = (state, plan_seq),
            NodeState::Ordering(s) => self.ordering = s,
            NodeState::ScoutTasking(s) => self.scout_tasking = Some(s),
            NodeState::Tracking(s) => self.tracking = s,
            NodeState::Recovery(s) => self.recovery = s,
            NodeState::EmergencyBrake(s) => self.emergency_brake = s,
        }
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::{Pose2, VehicleId};
    use glide_planner::core::PlannerInput;

    use super::*;
    use crate::lockstep::Flow;
    use crate::ugv::{Delivery, UgvConfig, UgvFlow};

    fn json<T: serde::Serialize>(v: &T) -> String {
        serde_json::to_string(v).unwrap()
    }

    #[test]
    fn each_cores_part_moves_into_another_state_alone() {
        let cfg = UgvConfig::default();
        let flow = || UgvFlow::new(&cfg, VehicleId(1), 7, Some(VehicleId(2)), None);
        let mut moved = flow();
        moved.handle(1_000, Delivery::Planner(PlannerInput::Pose(Pose2::new(3.0, 4.0, 0.5))), &mut |_| {});
        let (from, fresh) = (moved.snapshot(), flow().snapshot());
        assert_ne!(json(&from.planner), json(&fresh.planner), "the pose changed the planner's state");
        let mut state = fresh.clone();
        state.set_node(from.node(UgvNode::Planner).unwrap());
        assert_eq!(json(&state.planner), json(&from.planner));
        assert_eq!(json(&state.mapping), json(&fresh.mapping), "the other parts stay");
        for node in UgvNode::ALL {
            match from.node(node) {
                Some(part) => {
                    assert_eq!(part.node(), node);
                    let mut state = fresh.clone();
                    state.set_node(part);
                    assert_eq!(json(&state.node(node)), json(&from.node(node)), "{node:?}");
                }
                None => assert!(node >= UgvNode::DriveByWire, "{node:?} is a core"),
            }
        }
        let alone = UgvFlow::new(&cfg, VehicleId(1), 7, None, None).snapshot();
        assert!(alone.node(UgvNode::ScoutTasking).is_none(), "no scout, no scout tasking");
    }
}
