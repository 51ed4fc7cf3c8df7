//! The thin actor shell around [`RecoveryNode`]: every message goes to the node at the
//! vehicle's monotonic time; the `RecoveryRequest` it emits goes over the `Link`, and every
//! step, with the command it answered, to a sink the role's wiring sets up: the wiring
//! arbitrates between tracking's command and recovery's override, and forwards the blocking
//! area and the replan.

use glide_messages::local::ControlCommand;
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use std::sync::Arc;

use crate::config::RecoveryConfig;
use crate::node::{RecoveryNode, RecoveryOut};
use crate::watchdog::RecoveryStep;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "recovery";

pub use crate::node::RecoveryMsg;

/// Where each step goes, with the tracking command it answered (every command is answered:
/// the actuator's command comes from the arbitration of the two).
pub type RecoverySink = Arc<dyn Fn(ControlCommand, RecoveryStep) + Send + Sync>;

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct RecoveryActor;

/// What each incarnation starts from.
pub struct RecoveryArgs {
    /// Settings.
    pub config: RecoveryConfig,
    /// Vehicle limits and footprint.
    pub ugv: UgvParams,
    /// Where the request goes.
    pub link: SharedLink,
    /// This process's boot epoch.
    pub boot_epoch: u64,
    /// Where the local recovery goes.
    pub sink: RecoverySink,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<RecoveryMsg, RecoveryOut, crate::node::RecoveryState>,
}

/// The running incarnation's state.
pub struct RecoveryState {
    node: RecoveryNode,
    link: SharedLink,
    sink: RecoverySink,
    tap: CoreTap<RecoveryMsg, RecoveryOut, crate::node::RecoveryState>,
}

impl Actor for RecoveryActor {
    type Msg = RecoveryMsg;
    type State = RecoveryState;
    type Arguments = RecoveryArgs;

    async fn pre_start(
        &self,
        _myself: ActorRef<RecoveryMsg>,
        args: RecoveryArgs,
    ) -> Result<RecoveryState, ActorProcessingErr> {
        let node = RecoveryNode::new(args.config, &args.ugv, args.link.vehicle(), args.boot_epoch);
        tap::started(&args.tap, monotonic_us());
        Ok(RecoveryState { node, link: args.link, sink: args.sink, tap: args.tap })
    }

    async fn handle(
        &self,
        _myself: ActorRef<RecoveryMsg>,
        msg: RecoveryMsg,
        st: &mut RecoveryState,
    ) -> Result<(), ActorProcessingErr> {
        let (now_us, node) = (monotonic_us(), &mut st.node);
        let ((), outs) = tap::step(&st.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |o| emit(o)));
        tap::keyframe(&st.tap, now_us, || node.snapshot());
        for out in outs {
            match out {
                RecoveryOut::Request(request) => {
                    if let Err(e) = st.link.send(request) {
                        tracing::warn!("recovery request not sent: {e}");
                    }
                }
                RecoveryOut::Step { answered, step } => (st.sink)(answered, step),
            }
        }
        Ok(())
    }
}

/// The child spec: permanent. A restart forgets the progress history (a new window starts)
/// and re-arms the request.
pub fn child(
    config: RecoveryConfig,
    ugv: UgvParams,
    link: SharedLink,
    boot_epoch: u64,
    sink: RecoverySink,
    tap: CoreTap<RecoveryMsg, RecoveryOut, crate::node::RecoveryState>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((
            RecoveryActor,
            RecoveryArgs {
                config: config.clone(),
                ugv: ugv.clone(),
                link: link.clone(),
                boot_epoch,
                sink: sink.clone(),
                tap: tap.clone(),
            },
        ))
    })
}
