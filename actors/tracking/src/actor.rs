//! The thin actor shell around [`TrackingNode`]: a timer ticks it every
//! [`TrackingNode::period_us`], every message goes to the node at the vehicle's monotonic
//! time, and each command and arrival it emits goes to the sinks the tree wires up (the
//! drive-by-wire actor and recovery; ordering).

use std::sync::Arc;
use std::time::Duration;

use glide_messages::local::ControlCommand;
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::config::TrackingConfig;
use crate::controller::Arrival;
use crate::node::{TrackingNode, TrackingOut};

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "tracking";

pub use crate::node::TrackingMsg;

/// Where commands go.
pub type CommandSink = Arc<dyn Fn(ControlCommand) + Send + Sync>;
/// Where arrivals go.
pub type ArrivalSink = Arc<dyn Fn(Arrival) + Send + Sync>;

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrackingActor;

/// What each incarnation starts from.
pub struct TrackingArgs {
    /// Settings.
    pub config: TrackingConfig,
    /// Vehicle limits.
    pub ugv: UgvParams,
    /// Where commands go.
    pub commands: CommandSink,
    /// Where arrivals go.
    pub arrivals: ArrivalSink,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<TrackingMsg, TrackingOut, crate::node::TrackingState>,
}

/// The running incarnation's state.
pub struct TrackingState {
    node: TrackingNode,
    commands: CommandSink,
    arrivals: ArrivalSink,
    timer: ractor::concurrency::JoinHandle<()>,
    tap: CoreTap<TrackingMsg, TrackingOut, crate::node::TrackingState>,
}

impl Actor for TrackingActor {
    type Msg = TrackingMsg;
    type State = TrackingState;
    type Arguments = TrackingArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<TrackingMsg>,
        args: TrackingArgs,
    ) -> Result<TrackingState, ActorProcessingErr> {
        let node = TrackingNode::new(args.config, &args.ugv);
        let timer = myself.send_interval(Duration::from_micros(node.period_us()), || TrackingMsg::Tick);
        tap::started(&args.tap, monotonic_us());
        Ok(TrackingState { node, commands: args.commands, arrivals: args.arrivals, timer, tap: args.tap })
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<TrackingMsg>,
        st: &mut TrackingState,
    ) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<TrackingMsg>,
        msg: TrackingMsg,
        st: &mut TrackingState,
    ) -> Result<(), ActorProcessingErr> {
        let (now_us, node) = (monotonic_us(), &mut st.node);
        let ((), outs) = tap::step(&st.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |o| emit(o)));
        tap::keyframe(&st.tap, now_us, || node.snapshot());
        for out in outs {
            match out {
                TrackingOut::Command(c) => (st.commands)(c),
                TrackingOut::Arrival(a) => (st.arrivals)(a),
            }
        }
        Ok(())
    }
}

/// The child spec: permanent. A new incarnation starts at rest with straight road wheels
/// and steers from there within the rate limits.
pub fn child(
    config: TrackingConfig,
    ugv: UgvParams,
    commands: CommandSink,
    arrivals: ArrivalSink,
    tap: CoreTap<TrackingMsg, TrackingOut, crate::node::TrackingState>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((
            TrackingActor,
            TrackingArgs {
                config: config.clone(),
                ugv: ugv.clone(),
                commands: commands.clone(),
                arrivals: arrivals.clone(),
                tap: tap.clone(),
            },
        ))
    })
}
