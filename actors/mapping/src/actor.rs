//! The thin actor shell around [`MappingNode`]: inputs arrive in its mailbox, every change
//! of the planning window goes out as a [`GridUpdate`] to a sink the tree wires up (the
//! role's wiring: the planner, ordering, and the host's grid service through
//! [`crate::grid_service`]).
//!
//! The shell is the node's clock: for each message it reads
//! [`glide_runtime::clock::monotonic_us`] and hands the message to [`MappingNode::handle`]
//! with it; it forwards what the node emits to the sink, and counts and logs the inputs the
//! node rejects.

use std::sync::Arc;

use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::node::MappingNode;
pub use crate::node::{GridUpdate, MappingMsg};
use crate::MappingConfig;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "mapping";

/// Where grid updates go.
pub type GridSink = Arc<dyn Fn(GridUpdate) + Send + Sync>;

/// The mapping actor (stateless value; the [`MappingNode`] is its state).
#[derive(Debug, Clone, Copy, Default)]
pub struct MappingActor;

/// What a mapping actor starts from.
pub struct MappingArgs {
    /// Map and window config.
    pub config: MappingConfig,
    /// Vehicle limits (the dilation uses its width).
    pub ugv: UgvParams,
    /// The fleet's operating area: everything outside reads occupied.
    pub area: Option<glide_messages::Area>,
    /// Where window updates go.
    pub sink: GridSink,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<MappingMsg, GridUpdate, crate::MapperState>,
}

/// The actor's state.
pub struct MappingState {
    node: MappingNode,
    sink: GridSink,
    tap: CoreTap<MappingMsg, GridUpdate, crate::MapperState>,
    rejected: u64,
}

impl Actor for MappingActor {
    type Msg = MappingMsg;
    type State = MappingState;
    type Arguments = MappingArgs;

    async fn pre_start(
        &self,
        _myself: ActorRef<Self::Msg>,
        args: MappingArgs,
    ) -> Result<MappingState, ActorProcessingErr> {
        let node = MappingNode::new(args.config, &args.ugv).with_area(args.area);
        tap::started(&args.tap, monotonic_us());
        Ok(MappingState { node, sink: args.sink, tap: args.tap, rejected: 0 })
    }

    async fn handle(
        &self,
        _myself: ActorRef<Self::Msg>,
        msg: MappingMsg,
        state: &mut MappingState,
    ) -> Result<(), ActorProcessingErr> {
        let now_us = monotonic_us();
        let node = &mut state.node;
        let (result, updates) = tap::step(&state.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |u| emit(u)));
        tap::keyframe(&state.tap, now_us, || node.snapshot());
        for update in updates {
            (state.sink)(update);
        }
        // Bad outside input is dropped and counted, never a reason to restart the map.
        if let Err(e) = result {
            state.rejected += 1;
            tracing::warn!(error = %e, rejected = state.rejected, "mapping input rejected");
        }
        Ok(())
    }
}

/// The supervision child spec of the mapping actor (`"mapping"`, permanent).
pub fn child(
    config: MappingConfig,
    ugv: UgvParams,
    area: Option<glide_messages::Area>,
    sink: GridSink,
    tap: CoreTap<MappingMsg, GridUpdate, crate::MapperState>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        let args = MappingArgs {
            config: config.clone(),
            ugv: ugv.clone(),
            area: area.clone(),
            sink: sink.clone(),
            tap: tap.clone(),
        };
        Ok((MappingActor, args))
    })
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use glide_messages::geometry::{Point2, Pose2};
    use glide_messages::grid::{CellState, GridGeometry};
    use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport, VehicleId};

    use super::*;
    use crate::LidarWindow;

    #[tokio::test]
    async fn inputs_then_pose_publish_one_update() {
        let got: Arc<Mutex<Vec<GridUpdate>>> = Arc::default();
        let sink_got = got.clone();
        let sink: GridSink = Arc::new(move |u| sink_got.lock().unwrap().push(u));
        let args =
            MappingArgs { config: MappingConfig::default(), ugv: UgvParams::default(), area: None, sink, tap: None };
        let (actor, handle) = Actor::spawn(None, MappingActor, args).await.unwrap();
        let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq: 1, stamp_us: 0 };
        let wall = vec![Point2::new(5.0, -1.0), Point2::new(6.0, -1.0), Point2::new(6.0, 1.0), Point2::new(5.0, 1.0)];
        actor
            .send_message(MappingMsg::Obstacle(ObstacleReport {
                meta,
                footprint: wall,
                class: ObstacleClass::Wall,
                confidence: 1.0,
            }))
            .unwrap();
        actor
            .send_message(MappingMsg::Obstacle(ObstacleReport {
                meta,
                footprint: vec![],
                class: ObstacleClass::Wall,
                confidence: 1.0,
            }))
            .unwrap();
        actor.send_message(MappingMsg::Pose(Pose2::default())).unwrap();
        actor.send_message(MappingMsg::Pose(Pose2::default())).unwrap();
        // Drain: the messages above are handled in order before the actor stops.
        actor.drain().unwrap();
        handle.await.unwrap();
        let got = got.lock().unwrap();
        assert_eq!(got.len(), 1, "the second pose changed nothing");
        let u = &got[0];
        let (x, y) = u.geometry.cell_of(Point2::new(5.5, 0.0)).unwrap();
        assert_eq!(u.cells[u.geometry.index(x, y)], CellState::Occupied as u8);
        assert!(u.change.new_obstacles);
    }

    #[tokio::test]
    async fn blocked_areas_are_held_from_now_and_released_by_later_inputs() {
        let got: Arc<Mutex<Vec<GridUpdate>>> = Arc::default();
        let sink_got = got.clone();
        let sink: GridSink = Arc::new(move |u| sink_got.lock().unwrap().push(u));
        let args =
            MappingArgs { config: MappingConfig::default(), ugv: UgvParams::default(), area: None, sink, tap: None };
        let (actor, handle) = Actor::spawn(None, MappingActor, args).await.unwrap();
        let square = |cx: f64| {
            vec![
                Point2::new(cx - 1.0, -1.0),
                Point2::new(cx + 1.0, -1.0),
                Point2::new(cx + 1.0, 1.0),
                Point2::new(cx - 1.0, 1.0),
            ]
        };
        // Held for ever, held for no time (the next input's time releases it), and malformed.
        actor.send_message(MappingMsg::Blocked { footprint: square(8.0), hold_us: u64::MAX }).unwrap();
        actor.send_message(MappingMsg::Blocked { footprint: square(-8.0), hold_us: 0 }).unwrap();
        actor.send_message(MappingMsg::Blocked { footprint: vec![Point2::new(f64::NAN, 0.0); 4], hold_us: 1 }).unwrap();
        let g = GridGeometry { origin: Point2::new(-15.0, -15.0), resolution_m: 0.5, width: 60, height: 60 };
        let free = LidarWindow { geometry: g, cells: vec![CellState::Free as u8; g.len()] };
        for _ in 0..12 {
            actor.send_message(MappingMsg::Lidar(free.clone())).unwrap();
        }
        actor.send_message(MappingMsg::Pose(Pose2::default())).unwrap();
        actor.drain().unwrap();
        handle.await.unwrap();
        let got = got.lock().unwrap();
        let u = got.last().expect("the pose publishes the window");
        let at = |x: f64| {
            let (cx, cy) = u.geometry.cell_of(Point2::new(x, 0.25)).unwrap();
            CellState::from_byte(u.cells[u.geometry.index(cx, cy)])
        };
        assert_eq!(at(8.25), CellState::Occupied, "held through twelve all-free LiDAR windows");
        assert_eq!(at(-7.75), CellState::Free, "released, then cleared by the LiDAR");
        assert!(u.change.new_obstacles);
    }
}
