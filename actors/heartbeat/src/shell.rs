//! The heartbeat actor: on each tick, one `Heartbeat` (tree health) and one `VehicleState`
//! (from the [`StateBoard`]) over the Link.
//!
//! The message numbering ([`HeartbeatCore`]) lives outside the actor, shared by every
//! incarnation and by the safe-state announcer, so a restart never reuses a sequence
//! number (peers deduplicate on it).

use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime};

use glide_messages::wire::VehicleMode;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{unix_us, ChildSpec, RestartType, Severity, TreeView};
use ractor::{Actor, ActorProcessingErr, ActorRef};

use crate::config::HeartbeatConfig;
use crate::core::{HeartbeatCore, TreeHealth};
use crate::state::StateBoard;

/// The actor's name in its vehicle's tree.
pub const CHILD_NAME: &str = "heartbeat";

/// What survives the heartbeat's restarts.
#[derive(Clone)]
pub struct HeartbeatShared {
    /// Message numbering for this boot.
    pub core: Arc<Mutex<HeartbeatCore>>,
    /// The latest vehicle state.
    pub board: StateBoard,
    /// Where the messages go.
    pub link: SharedLink,
    /// Process start, for `uptime_s`.
    pub started: Instant,
    /// Rate.
    pub config: HeartbeatConfig,
}

impl std::fmt::Debug for HeartbeatShared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HeartbeatShared").field("config", &self.config).finish()
    }
}

impl HeartbeatShared {
    /// State for vehicle `link.vehicle()` in boot `boot_epoch`.
    pub fn new(link: SharedLink, boot_epoch: u64, board: StateBoard, config: HeartbeatConfig) -> Self {
        let core = Arc::new(Mutex::new(HeartbeatCore::new(link.vehicle(), boot_epoch)));
        Self { core, board, link, started: Instant::now(), config }
    }

    /// Send one heartbeat and one vehicle state with `health` (and `mode` overriding the
    /// board's when given). Returns the first link error, if any.
    pub fn publish(&self, health: TreeHealth, mode: Option<VehicleMode>) -> Result<(), glide_runtime::link::LinkError> {
        let stamp_us = unix_us(SystemTime::now());
        let uptime_s = self.started.elapsed().as_secs().min(u64::from(u32::MAX)) as u32;
        let s = self.board.get();
        let (hb, st) = {
            let mut core = self.core.lock().unwrap_or_else(|p| p.into_inner());
            let hb = core.heartbeat(stamp_us, uptime_s, health);
            let st = core.state(stamp_us, s.pose, s.altitude_m, s.velocity_mps, mode.unwrap_or(s.mode));
            (hb, st)
        };
        self.link.send(hb)?;
        self.link.send(st)
    }
}

/// Heartbeat messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeartbeatMsg {
    /// Time to publish.
    Tick,
}

/// The actor (stateless: see [`HeartbeatShared`]).
#[derive(Debug)]
pub struct HeartbeatActor;

/// What each incarnation is started with.
#[derive(Debug)]
pub struct HeartbeatArgs {
    /// Shared across incarnations.
    pub shared: HeartbeatShared,
    /// The tree's health and alarms.
    pub tree: TreeView,
}

/// The running incarnation's state.
#[derive(Debug)]
pub struct HeartbeatState {
    args: HeartbeatArgs,
    link_failing: bool,
    _timer: ractor::concurrency::JoinHandle<()>,
}

const LINK_ALARM: &str = "heartbeat/link";

impl Actor for HeartbeatActor {
    type Msg = HeartbeatMsg;
    type State = HeartbeatState;
    type Arguments = HeartbeatArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<HeartbeatMsg>,
        args: HeartbeatArgs,
    ) -> Result<HeartbeatState, ActorProcessingErr> {
        let _ = myself.cast(HeartbeatMsg::Tick);
        let timer = myself.send_interval(args.shared.config.period(), || HeartbeatMsg::Tick);
        Ok(HeartbeatState { args, link_failing: false, _timer: timer })
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<HeartbeatMsg>,
        st: &mut HeartbeatState,
    ) -> Result<(), ActorProcessingErr> {
        st._timer.abort();
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<HeartbeatMsg>,
        msg: HeartbeatMsg,
        st: &mut HeartbeatState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            HeartbeatMsg::Tick => {
                let (running, total, safe_state) = st.args.tree.health();
                let health = TreeHealth { running, total, safe_state };
                match st.args.shared.publish(health, None) {
                    Ok(()) if st.link_failing => {
                        st.link_failing = false;
                        st.args.tree.alarms().clear(LINK_ALARM);
                    }
                    Ok(()) => {}
                    // A full outbox is the link's trouble, not a reason to crash the heartbeat.
                    Err(e) if !st.link_failing => {
                        st.link_failing = true;
                        st.args.tree.alarms().raise(LINK_ALARM, Severity::Warning, format!("heartbeat not sent: {e}"));
                    }
                    Err(_) => {}
                }
            }
        }
        Ok(())
    }
}

/// The heartbeat's child spec: permanent, first in every role's tree.
pub fn child(shared: HeartbeatShared) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok((HeartbeatActor, HeartbeatArgs { shared: shared.clone(), tree: ctx.tree().clone() }))
    })
}
