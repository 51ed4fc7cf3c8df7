//! The thin actor shell around [`ScoutTaskingNode`]: a timer ticks it every
//! [`ScoutTaskingNode::period_us`], every message goes to the node at the vehicle's
//! monotonic time, and each task it emits goes over the `Link`.

use glide_messages::{VehicleId, WireMessage};
use glide_runtime::clock::monotonic_us;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::config::ScoutTaskingConfig;
use crate::node::ScoutTaskingNode;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "scout-tasking";

pub use crate::node::ScoutTaskingMsg;

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct ScoutTaskingActor;

/// What each incarnation starts from.
pub struct ScoutTaskingArgs {
    /// Settings.
    pub config: ScoutTaskingConfig,
    /// Where tasks go.
    pub link: SharedLink,
    /// The scout being tasked.
    pub scout: VehicleId,
    /// This process's boot epoch (for message identity).
    pub boot_epoch: u64,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<ScoutTaskingMsg, WireMessage, crate::node::ScoutTaskingState>,
}

/// The running incarnation's state.
pub struct ScoutTaskingState {
    node: ScoutTaskingNode,
    link: SharedLink,
    timer: ractor::concurrency::JoinHandle<()>,
    tap: CoreTap<ScoutTaskingMsg, WireMessage, crate::node::ScoutTaskingState>,
}

impl Actor for ScoutTaskingActor {
    type Msg = ScoutTaskingMsg;
    type State = ScoutTaskingState;
    type Arguments = ScoutTaskingArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<ScoutTaskingMsg>,
        args: ScoutTaskingArgs,
    ) -> Result<ScoutTaskingState, ActorProcessingErr> {
        let node = ScoutTaskingNode::new(args.config, args.link.vehicle(), args.boot_epoch, args.scout);
        let timer = myself.send_interval(std::time::Duration::from_micros(node.period_us()), || ScoutTaskingMsg::Tick);
        tap::started(&args.tap, monotonic_us());
        Ok(ScoutTaskingState { node, link: args.link, timer, tap: args.tap })
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<ScoutTaskingMsg>,
        st: &mut ScoutTaskingState,
    ) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<ScoutTaskingMsg>,
        msg: ScoutTaskingMsg,
        st: &mut ScoutTaskingState,
    ) -> Result<(), ActorProcessingErr> {
        let (now_us, node) = (monotonic_us(), &mut st.node);
        let ((), tasks) = tap::step(&st.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |t| emit(t)));
        tap::keyframe(&st.tap, now_us, || node.snapshot());
        for task in tasks {
            // A full outbox is the link's trouble; the next task supersedes this one.
            if let Err(e) = st.link.send(task) {
                tracing::warn!("scout task not sent: {e}");
            }
        }
        Ok(())
    }
}

/// The child spec: permanent (a restart loses only the latest inputs, resent by peers).
pub fn child(
    config: ScoutTaskingConfig,
    link: SharedLink,
    scout: VehicleId,
    boot_epoch: u64,
    tap: CoreTap<ScoutTaskingMsg, WireMessage, crate::node::ScoutTaskingState>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        let args = ScoutTaskingArgs { config: config.clone(), link: link.clone(), scout, boot_epoch, tap: tap.clone() };
        Ok((ScoutTaskingActor, args))
    })
}
