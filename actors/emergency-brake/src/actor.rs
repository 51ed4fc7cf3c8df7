//! The thin actor shell around [`EmergencyBrakeNode`]: every message goes to the node at
//! the vehicle's monotonic time; each command it answers goes to a sink the role's wiring
//! sets up (on to drive-by-wire), and its events to the tree's alarm board as
//! [`ALARM`]: a warning that says why while it brakes, an info line once it lets go.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use glide_messages::local::ControlCommand;
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, RestartType, Severity};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::config::EmergencyBrakeConfig;
use crate::node::{BrakeCounters, EmergencyBrakeNode, EmergencyBrakeOut};

pub use crate::node::EmergencyBrakeMsg;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "emergency-brake";

/// The alarm the shell raises.
pub const ALARM: &str = "safety/emergency-brake";

/// Where the answered commands go.
pub type CommandSink = Arc<dyn Fn(ControlCommand) + Send + Sync>;

/// Counters shown in `glide status`; kept across restarts.
#[derive(Debug, Clone, Default)]
pub struct BrakeShellCounters {
    /// Commands answered.
    pub commands: Arc<AtomicU64>,
    /// Of those, answered with a brake.
    pub braked: Arc<AtomicU64>,
    /// Times braking started.
    pub engagements: Arc<AtomicU64>,
    /// Inputs refused (point clouds, poses).
    pub rejected: Arc<AtomicU64>,
}

impl BrakeShellCounters {
    /// Add what the node did between `before` and `after`.
    fn add(&self, before: BrakeCounters, after: BrakeCounters) {
        let add = |c: &AtomicU64, a: u64, b: u64| {
            c.fetch_add(a.saturating_sub(b), Ordering::Relaxed);
        };
        add(&self.commands, after.commands, before.commands);
        add(&self.braked, after.braked, before.braked);
        add(&self.engagements, after.engagements, before.engagements);
        add(&self.rejected, after.rejected, before.rejected);
    }
}

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct EmergencyBrakeActor;

/// What each incarnation starts from.
pub struct EmergencyBrakeArgs {
    /// Settings.
    pub config: EmergencyBrakeConfig,
    /// Vehicle footprint and limits.
    pub ugv: UgvParams,
    /// Where commands go.
    pub commands: CommandSink,
    /// Where the alarm goes.
    pub alarms: AlarmBoard,
    /// Status counters.
    pub counters: BrakeShellCounters,
    /// Sees every step of the node, and its state when it asks (the flight recorder).
    pub tap: CoreTap<EmergencyBrakeMsg, EmergencyBrakeOut, crate::node::EmergencyBrakeState>,
}

/// The running incarnation's state.
pub struct EmergencyBrakeState {
    node: EmergencyBrakeNode,
    args: EmergencyBrakeArgs,
}

impl Actor for EmergencyBrakeActor {
    type Msg = EmergencyBrakeMsg;
    type State = EmergencyBrakeState;
    type Arguments = EmergencyBrakeArgs;

    async fn pre_start(
        &self,
        _myself: ActorRef<EmergencyBrakeMsg>,
        args: EmergencyBrakeArgs,
    ) -> Result<EmergencyBrakeState, ActorProcessingErr> {
        tap::started(&args.tap, monotonic_us());
        Ok(EmergencyBrakeState { node: EmergencyBrakeNode::new(args.config.clone(), &args.ugv), args })
    }

    async fn handle(
        &self,
        _myself: ActorRef<EmergencyBrakeMsg>,
        msg: EmergencyBrakeMsg,
        st: &mut EmergencyBrakeState,
    ) -> Result<(), ActorProcessingErr> {
        let before = st.node.counters();
        let (now_us, node, args) = (monotonic_us(), &mut st.node, &st.args);
        let (result, outs) = tap::step(&args.tap, now_us, msg, |m, emit| node.handle(now_us, m, &mut |o| emit(o)));
        tap::keyframe(&args.tap, now_us, || node.snapshot());
        for out in outs {
            match out {
                EmergencyBrakeOut::Command(c) => (args.commands)(c),
                EmergencyBrakeOut::Engaged(reason) => {
                    args.alarms.raise(ALARM, Severity::Warning, format!("braking: {reason}"));
                }
                EmergencyBrakeOut::Released(release) => args.alarms.raise(ALARM, Severity::Info, release.to_string()),
            }
        }
        if let Err(e) = result {
            tracing::warn!("emergency brake: {e}");
        }
        st.args.counters.add(before, st.node.counters());
        Ok(())
    }
}

/// The child spec: permanent. A new incarnation has no evidence and brakes every command
/// until fresh evidence and a pose arrive.
pub fn child(
    config: EmergencyBrakeConfig,
    ugv: UgvParams,
    commands: CommandSink,
    counters: BrakeShellCounters,
    tap: CoreTap<EmergencyBrakeMsg, EmergencyBrakeOut, crate::node::EmergencyBrakeState>,
) -> ChildSpec {
    let c = counters.clone();
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok((
            EmergencyBrakeActor,
            EmergencyBrakeArgs {
                config: config.clone(),
                ugv: ugv.clone(),
                commands: commands.clone(),
                alarms: ctx.alarms().clone(),
                counters: counters.clone(),
                tap: tap.clone(),
            },
        ))
    })
    .with_counter("commands", c.commands)
    .with_counter("braked", c.braked)
    .with_counter("engagements", c.engagements)
    .with_counter("rejected", c.rejected)
}
