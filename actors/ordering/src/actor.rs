//! The thin actor shell around [`OrderingNode`]: inputs arrive in its mailbox, each is
//! handed to [`OrderingNode::handle`] with the vehicle's monotonic clock
//! ([`glide_runtime::clock::monotonic_us`]), and every changed order the node emits goes to
//! a sink the tree wires up (the planner's target, scout tasking's extension). After each
//! input the shell publishes how many matrices have been computed (for `glide status`).

use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};
use std::sync::Arc;

use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::config::OrderingConfig;
use crate::node::OrderingNode;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "ordering";
pub use crate::node::{OrderUpdate, OrderingMsg};

/// Where changed orders go.
pub type OrderSink = Arc<dyn Fn(OrderUpdate) + Send + Sync>;

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct OrderingActor;

/// What each incarnation starts from.
pub struct OrderingArgs {
    /// Settings.
    pub config: OrderingConfig,
    /// Vehicle limits (top speed costs the matrix).
    pub ugv: UgvParams,
    /// Where changed orders go.
    pub sink: OrderSink,
    /// Where the shell publishes the number of matrix computations after each update:
    /// the total over every incarnation that was given this counter.
    pub recomputations: Arc<AtomicU64>,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<OrderingMsg, OrderUpdate, crate::node::OrderingState>,
}

/// The running incarnation's state.
pub struct OrderingState {
    node: OrderingNode,
    sink: OrderSink,
    recomputations: Arc<AtomicU64>,
    /// The counter's value when this incarnation started.
    recomputations_before: u64,
    tap: CoreTap<OrderingMsg, OrderUpdate, crate::node::OrderingState>,
}

impl Actor for OrderingActor {
    type Msg = OrderingMsg;
    type State = OrderingState;
    type Arguments = OrderingArgs;

    async fn pre_start(
        &self,
        _myself: ActorRef<OrderingMsg>,
        args: OrderingArgs,
    ) -> Result<OrderingState, ActorProcessingErr> {
        let recomputations_before = args.recomputations.load(AtomicOrdering::Relaxed);
        tap::started(&args.tap, monotonic_us());
        Ok(OrderingState {
            node: OrderingNode::new(args.config, &args.ugv),
            sink: args.sink,
            recomputations: args.recomputations,
            recomputations_before,
            tap: args.tap,
        })
    }

    async fn handle(
        &self,
        _myself: ActorRef<OrderingMsg>,
        msg: OrderingMsg,
        st: &mut OrderingState,
    ) -> Result<(), ActorProcessingErr> {
        let now_us = monotonic_us();
        // The node emits at most one order per input; the count is published before it.
        let node = &mut st.node;
        let ((), updates) = tap::step(&st.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |u| emit(u)));
        tap::keyframe(&st.tap, now_us, || node.snapshot());
        st.recomputations.store(st.recomputations_before + st.node.recomputations(), AtomicOrdering::Relaxed);
        for update in updates {
            (st.sink)(update);
        }
        Ok(())
    }
}

/// The child spec: permanent. A restart forgets reached victims; the tree should resend
/// the remaining list. `recomputations` receives the number of matrix computations after
/// each update, counted across restarts.
pub fn child(
    config: OrderingConfig,
    ugv: UgvParams,
    sink: OrderSink,
    recomputations: Arc<AtomicU64>,
    tap: CoreTap<OrderingMsg, OrderUpdate, crate::node::OrderingState>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((
            OrderingActor,
            OrderingArgs {
                config: config.clone(),
                ugv: ugv.clone(),
                sink: sink.clone(),
                recomputations: recomputations.clone(),
                tap: tap.clone(),
            },
        ))
    })
}
