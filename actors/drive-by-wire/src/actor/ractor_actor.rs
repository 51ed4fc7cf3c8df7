//! The loop as a ractor actor, for the supervision tree.

use std::sync::{Arc, Mutex};

use glide_runtime::config::UgvParams;
use ractor::{Actor, ActorProcessingErr, ActorRef, RpcReplyPort};
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;

use super::{run_loop, DbwMsg};
use crate::bus::CanBus;
use crate::codec::FirmwareVersion;
use crate::config::DriveByWireConfig;
use crate::core::{Alarm, DbwStatus, DriveByWire, Mode};
use glide_runtime::supervisor::{AlarmBoard, Severity};

/// The firmware PACMOD reported, kept across incarnations by the child factory so a
/// restarted actor can [`DriveByWire::resume`] within PACMOD's 100 ms timeout (and keep
/// braking) instead of waiting a second for the next SOFTWARE_VERSION_RPT.
#[derive(Debug, Clone, Default)]
pub struct FirmwareMemory(Arc<Mutex<Option<FirmwareVersion>>>);

impl FirmwareMemory {
    /// The core for the next incarnation: resumed when a firmware is remembered.
    pub fn core(&self, cfg: DriveByWireConfig, ugv: UgvParams) -> DriveByWire {
        match *self.0.lock().unwrap_or_else(|p| p.into_inner()) {
            Some(fw) => DriveByWire::resume(cfg, ugv, fw),
            None => DriveByWire::new(cfg, ugv),
        }
    }

    fn remember(&self, fw: Option<FirmwareVersion>) {
        if fw.is_some() {
            *self.0.lock().unwrap_or_else(|p| p.into_inner()) = fw;
        }
    }
}

/// The `glide status` key of a core alarm: `drive-by-wire/stale-reports` and the like.
pub fn alarm_key(alarm: Alarm) -> String {
    let mut key = String::from("drive-by-wire/");
    for (i, c) in format!("{alarm:?}").chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            key.push('-');
        }
        key.push(c.to_ascii_lowercase());
    }
    key
}

/// How bad a core alarm is for the operator: conditions that keep the cart from driving
/// are critical, the rest warnings.
fn alarm_severity(alarm: Alarm) -> Severity {
    match alarm {
        Alarm::StaleReports
        | Alarm::ReportedFault
        | Alarm::UnknownFirmware
        | Alarm::EstopPressed
        | Alarm::PacmodNotEnabled
        | Alarm::BusError => Severity::Critical,
        Alarm::SpeedUnavailable
        | Alarm::HumanOverride
        | Alarm::RejectedCommand
        | Alarm::DeadmanBraking
        | Alarm::SafeState => Severity::Warning,
    }
}

/// Mirror the core's alarms onto the tree's board whenever the status changes; clear them
/// all when this incarnation ends (its successor raises what still holds).
async fn sync_alarms(mut status: watch::Receiver<DbwStatus>, board: AlarmBoard) {
    let mut shown: Vec<Alarm> = Vec::new();
    while status.changed().await.is_ok() {
        let now = status.borrow_and_update().alarms.clone();
        for gone in shown.iter().filter(|a| !now.contains(a)) {
            board.clear(&alarm_key(*gone));
        }
        for new in now.iter().filter(|a| !shown.contains(a)) {
            board.raise(alarm_key(*new), alarm_severity(*new), format!("{new:?}"));
        }
        shown = now;
    }
    for a in shown {
        board.clear(&alarm_key(a));
    }
}

/// Show `observer` the core's mode now and whenever it changes.
async fn report_modes(mut status: watch::Receiver<DbwStatus>, observer: ModeObserver) {
    let mut shown = status.borrow_and_update().mode;
    observer(shown);
    while status.changed().await.is_ok() {
        let now = status.borrow_and_update().mode;
        if now != shown {
            shown = now;
            observer(now);
        }
    }
}

/// Tell the loop whenever the probe's answer changes (checked every `period`).
async fn watch_safe_state(probe: SafeStateProbe, period: std::time::Duration, inbox: mpsc::Sender<DbwMsg>) {
    let mut held = false;
    let mut tick = tokio::time::interval(period);
    loop {
        tick.tick().await;
        let now = probe();
        if now != held {
            held = now;
            if now {
                tracing::warn!("drive-by-wire: the vehicle's safe state is held, braking");
            }
            if inbox.send(DbwMsg::SafeState(now)).await.is_err() {
                return;
            }
        }
    }
}

/// The drive-by-wire actor. Its messages are [`DbwMsg`]s plus a status query; each
/// incarnation opens its bus in `pre_start` (the factory passes a fresh one) and runs the
/// command loop in a task it owns. If the loop ends (the bus closed), the actor fails so the
/// supervisor restarts it, with no backoff.
#[derive(Debug)]
pub struct DriveByWireActor<B>(std::marker::PhantomData<fn() -> B>);

impl<B> Default for DriveByWireActor<B> {
    fn default() -> Self {
        Self(std::marker::PhantomData)
    }
}

/// Answers "is the vehicle's safe state held?" (the supervision tree's mode). Asked once
/// per command period.
pub type SafeStateProbe = Arc<dyn Fn() -> bool + Send + Sync>;

/// Told the enable sequence's [`Mode`] at start and at every change (the vehicle state the
/// heartbeat sends follows it).
pub type ModeObserver = Arc<dyn Fn(Mode) + Send + Sync>;

/// What an incarnation starts from.
pub struct DriveByWireArgs<B> {
    /// The bus (real, simulated, logged).
    pub bus: B,
    /// The core: [`FirmwareMemory::core`] (resumed after a restart, new at first start).
    pub core: DriveByWire,
    /// Where the reported firmware is kept for the next incarnation.
    pub memory: FirmwareMemory,
    /// The tree's safe state. When the root escalates, the safe-state hook brakes on its own
    /// bus connection before the children are stopped; the probe makes this actor brake too
    /// from its next period instead of sending its last command until the deadman fires.
    pub safe_state: Option<SafeStateProbe>,
    /// Where the core's alarms (stale reports, faults, e-stop, override, deadman, …) are
    /// shown in `glide status`, as `drive-by-wire/<condition>`.
    pub alarms: Option<AlarmBoard>,
    /// Told the mode at start and at every change, if given.
    pub modes: Option<ModeObserver>,
}

/// Messages of [`DriveByWireActor`].
#[derive(Debug)]
pub enum DbwActorMsg {
    /// Forwarded to the loop.
    Input(DbwMsg),
    /// The latest status.
    Status(RpcReplyPort<DbwStatus>),
    /// The loop ended (sent by the loop's watcher).
    LoopEnded(String),
}

/// The actor's state.
pub struct DbwActorState {
    memory: FirmwareMemory,
    inbox: mpsc::Sender<DbwMsg>,
    status: watch::Receiver<DbwStatus>,
    task: JoinHandle<()>,
    watcher: Option<JoinHandle<()>>,
    alarm_sync: Option<JoinHandle<()>>,
    mode_report: Option<JoinHandle<()>>,
}

impl<B> Actor for DriveByWireActor<B>
where
    B: CanBus + 'static,
    B::Frame: 'static,
{
    type Msg = DbwActorMsg;
    type State = DbwActorState;
    type Arguments = DriveByWireArgs<B>;

    async fn pre_start(
        &self,
        myself: ActorRef<Self::Msg>,
        args: Self::Arguments,
    ) -> Result<Self::State, ActorProcessingErr> {
        let (tx, rx) = mpsc::channel(64);
        let DriveByWireArgs { bus, core, memory, safe_state, alarms, modes } = args;
        let period = std::time::Duration::from_micros(core.config().period_us());
        let watcher = safe_state.map(|probe| tokio::spawn(watch_safe_state(probe, period, tx.clone())));
        let (status_tx, status_rx) = watch::channel(core.status());
        let alarm_sync = alarms.map(|board| tokio::spawn(sync_alarms(status_rx.clone(), board)));
        let mode_report = modes.map(|observer| tokio::spawn(report_modes(status_rx.clone(), observer)));
        let task = tokio::spawn(async move {
            let exit = run_loop(bus, core, rx, status_tx).await;
            let _ = myself.cast(DbwActorMsg::LoopEnded(exit.to_string()));
        });
        Ok(DbwActorState { memory, inbox: tx, status: status_rx, task, watcher, alarm_sync, mode_report })
    }

    async fn post_stop(&self, _myself: ActorRef<Self::Msg>, state: &mut Self::State) -> Result<(), ActorProcessingErr> {
        state.task.abort();
        for task in [&state.watcher, &state.alarm_sync, &state.mode_report].into_iter().flatten() {
            task.abort();
        }
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<Self::Msg>,
        message: Self::Msg,
        state: &mut Self::State,
    ) -> Result<(), ActorProcessingErr> {
        match message {
            DbwActorMsg::Input(m) => {
                state.memory.remember(state.status.borrow().firmware);
                // Never block the mailbox on a full loop inbox: a dropped command is covered
                // by the next one (30 Hz) or by the deadman.
                if state.inbox.try_send(m).is_err() {
                    tracing::debug!("drive-by-wire loop inbox full; command dropped");
                }
                Ok(())
            }
            DbwActorMsg::Status(reply) => {
                let _ = reply.send(state.status.borrow().clone());
                Ok(())
            }
            DbwActorMsg::LoopEnded(why) => Err(format!("drive-by-wire loop ended: {why}").into()),
        }
    }
}
