//! The thin shell: a `ractor` actor on a real MAVLink connection (UDP, TCP or serial, from
//! the config's connection string). It feeds received frames and a 50 Hz tick to the
//! [`AutopilotCore`] and sends what the core answers. Other actors read telemetry and the
//! link state through an [`AutopilotHandle`] (a shared, briefly locked core), synchronously.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use mavlink::dialects::common::MavMessage;
use mavlink::{AsyncConnection, AsyncMavConnection, MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavlinkVersion};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

use glide_messages::wire::ScoutTask;
use glide_messages::VehicleId;
use glide_runtime::config::Datum;
use glide_runtime::supervisor::{AlarmBoard, PanelBoard, Severity};

use crate::battery::{BatteryReturnStatus, ReturnState};
use crate::bridge::AutopilotCore;
use crate::clock::monotonic_us;
use crate::codec::Signer;
use crate::config::AutopilotConfig;
use crate::link_state::LinkState;
use crate::signing::{KeyFileError, SigningKey};
use crate::telemetry::{TelemetryError, UavPose};

/// The core's work is due at most this often.
const TICK: Duration = Duration::from_millis(20);

/// Messages of the autopilot actor.
pub enum AutopilotMsg {
    /// A frame the reader task received.
    Frame(Box<MAVLinkMessageRaw>),
    /// Periodic work.
    Tick,
    /// A scout task from the link (ignored unless it names this vehicle).
    Task(ScoutTask),
    /// The receive side failed: the actor stops (and its supervisor restarts it).
    ReaderFailed(String),
}

impl std::fmt::Debug for AutopilotMsg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AutopilotMsg::Frame(raw) => write!(f, "Frame(msgid {})", raw.message_id()),
            AutopilotMsg::Tick => f.write_str("Tick"),
            AutopilotMsg::Task(t) => write!(f, "Task({t:?})"),
            AutopilotMsg::ReaderFailed(e) => write!(f, "ReaderFailed({e})"),
        }
    }
}

/// Shared read access to the bridge, for geolocation and `glide status`.
#[derive(Debug, Clone)]
pub struct AutopilotHandle {
    core: Arc<Mutex<AutopilotCore>>,
}

impl AutopilotHandle {
    /// A handle on a fresh core for `config` about the fleet `datum`. Loads and checks the
    /// signing key when one is configured.
    pub fn new(config: AutopilotConfig, datum: &Datum) -> Result<Self, KeyFileError> {
        let signer = match &config.signing.key_path {
            Some(p) => Some(Signer::new(&SigningKey::load(p)?, config.signing.link_id, config.signing.required)),
            None => None,
        };
        Ok(Self { core: Arc::new(Mutex::new(AutopilotCore::new(config, datum, signer))) })
    }

    fn with<R>(&self, f: impl FnOnce(&mut AutopilotCore) -> R) -> R {
        // A panic while holding the lock leaves a core that is still consistent per call.
        f(&mut self.core.lock().unwrap_or_else(PoisonError::into_inner))
    }

    /// Attitude, fleet-ENU position and height above ground at companion time `t_us`
    /// (microseconds of CLOCK_MONOTONIC, see [`crate::clock::monotonic_us`]).
    pub fn pose_at(&self, t_us: u64) -> Result<UavPose, TelemetryError> {
        self.with(|c| c.telemetry().pose_at(t_us))
    }

    /// The link's health now.
    pub fn link_state(&self) -> LinkState {
        self.with(|c| c.link_state(monotonic_us()))
    }

    /// The mission to upload and fly (see [`AutopilotCore::set_mission`]).
    pub fn set_mission(&self, mission: crate::mission::Mission) {
        self.with(|c| c.set_mission(mission));
    }

    /// Run `f` on the core (tests, diagnostics).
    pub fn inspect<R>(&self, f: impl FnOnce(&AutopilotCore) -> R) -> R {
        self.with(|c| f(c))
    }
}

/// What the actor is started with.
#[derive(Debug, Clone)]
pub struct AutopilotArgs {
    /// The `[autopilot]` section (its `connection` is opened).
    pub config: AutopilotConfig,
    /// This vehicle: tasks for other scouts are ignored.
    pub vehicle: VehicleId,
    /// The shared core (create it with [`AutopilotHandle::new`] and keep a clone).
    pub handle: AutopilotHandle,
    /// Where the link-lost alarm goes (`autopilot/link-lost`), if anywhere.
    pub alarms: Option<AlarmBoard>,
    /// Where the vehicle's state goes (the [`PANEL`] panel of `glide status`), if anywhere.
    pub panels: Option<PanelBoard>,
    /// Who sees every message sent to PX4 (the flight recorder), if anyone.
    pub sent: Option<SentObserver>,
}

/// Sees every MAVLink message the bridge sends PX4, decoded, as it is sent; it must not
/// block.
#[derive(Clone)]
pub struct SentObserver(pub Arc<dyn Fn(&MavMessage) + Send + Sync>);

impl std::fmt::Debug for SentObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SentObserver")
    }
}

/// The autopilot actor.
#[derive(Debug, Default)]
pub struct AutopilotActor;

/// The actor's state.
pub struct AutopilotState {
    vehicle: VehicleId,
    handle: AutopilotHandle,
    conn: Arc<AsyncConnection<MavMessage>>,
    reader: JoinHandle<()>,
    ticker: JoinHandle<()>,
    alarms: Option<AlarmBoard>,
    panels: Option<PanelBoard>,
    last_panel_us: Option<u64>,
    was_connected: Option<bool>,
    battery_alarm: Option<ReturnState>,
    sent: Option<SentObserver>,
}

impl std::fmt::Debug for AutopilotState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AutopilotState").field("vehicle", &self.vehicle).finish_non_exhaustive()
    }
}

impl AutopilotState {
    fn update_battery_alarm(&mut self, b: &BatteryReturnStatus) {
        if self.battery_alarm == Some(b.state) {
            return;
        }
        self.battery_alarm = Some(b.state);
        let Some(alarms) = &self.alarms else { return };
        match battery_alarm(b) {
            Some((severity, message)) => alarms.raise(BATTERY_LOW_ALARM, severity, message),
            None => {
                alarms.clear(BATTERY_LOW_ALARM);
            }
        }
    }

    fn update_alarm(&mut self, link: &LinkState) {
        if self.was_connected == Some(link.connected) {
            return;
        }
        self.was_connected = Some(link.connected);
        let Some(alarms) = &self.alarms else { return };
        if link.connected {
            alarms.clear(LINK_LOST_ALARM);
        } else {
            alarms.raise(
                LINK_LOST_ALARM,
                Severity::Critical,
                format!("no autopilot heartbeat: telemetry and setpoints are stale ({})", link.summary()),
            );
        }
    }
}

/// The alarm raised while no autopilot heartbeat arrives.
pub const LINK_LOST_ALARM: &str = "autopilot/link-lost";

/// The alarm raised once the battery is below `[autopilot.battery] return_at_percent`.
pub const BATTERY_LOW_ALARM: &str = "autopilot/battery-low";

/// The battery-low alarm for a watch in `b`'s state: `None` while the charge is fine.
pub fn battery_alarm(b: &BatteryReturnStatus) -> Option<(Severity, String)> {
    let pct = b.remaining_pct.map_or("?".into(), |p| p.to_string());
    let head = format!("battery {pct} % (return at {} %)", b.return_at_percent);
    Some(match b.state {
        ReturnState::Normal | ReturnState::Dipping => return None,
        ReturnState::LowOnGround => (Severity::Warning, format!("{head}: on the ground, no flight is started")),
        ReturnState::Commanding => (
            Severity::Critical,
            format!(
                "{head}: commanding return to launch, not accepted yet ({} sent{})",
                b.commands_sent,
                b.last_refusal.as_ref().map_or(String::new(), |r| format!(", refused: {r}"))
            ),
        ),
        ReturnState::Returning if b.by_px4 => {
            (Severity::Warning, format!("{head}: PX4 returns or lands by itself; the mission is over for this UAV"))
        }
        ReturnState::Returning => {
            (Severity::Warning, format!("{head}: returning to launch; the mission is over for this UAV"))
        }
    })
}

/// The panel of `glide status` holding the flight controller's state
/// ([`crate::VehicleState`]), refreshed every [`PANEL_PERIOD_US`].
pub const PANEL: &str = "autopilot";

/// How often the panel is refreshed, microseconds.
pub const PANEL_PERIOD_US: u64 = 500_000;

async fn send_all(conn: &AsyncConnection<MavMessage>, frames: Vec<MAVLinkV2MessageRaw>, sent: &Option<SentObserver>) {
    for f in frames {
        if let Some(SentObserver(observe)) = sent {
            // The core's own encoding decodes; a frame that did not would not be shown.
            if let Ok(msg) = <MavMessage as mavlink::Message>::parse(MavlinkVersion::V2, f.message_id(), f.payload()) {
                observe(&msg);
            }
        }
        if let Err(e) = conn.send_raw(&MAVLinkMessageRaw::V2(f)).await {
            tracing::debug!(%e, "MAVLink send failed");
        }
    }
}

impl Actor for AutopilotActor {
    type Msg = AutopilotMsg;
    type State = AutopilotState;
    type Arguments = AutopilotArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<Self::Msg>,
        args: Self::Arguments,
    ) -> Result<Self::State, ActorProcessingErr> {
        let mut conn = mavlink::connect_async::<MavMessage>(&args.config.connection)
            .await
            .map_err(|e| format!("cannot open MAVLink connection {}: {e}", args.config.connection))?;
        conn.set_protocol_version(MavlinkVersion::V2);
        // Let MAVLink 1 frames through to the core, which counts and drops them.
        conn.set_allow_recv_any_version(true);
        let conn = Arc::new(conn);
        let reader = {
            let conn = conn.clone();
            let me = myself.clone();
            tokio::spawn(async move {
                loop {
                    match conn.recv_raw().await {
                        Ok(raw) => {
                            if me.cast(AutopilotMsg::Frame(Box::new(raw))).is_err() {
                                break;
                            }
                        }
                        Err(e) => {
                            let _ = me.cast(AutopilotMsg::ReaderFailed(e.to_string()));
                            break;
                        }
                    }
                }
            })
        };
        let ticker = myself.send_interval(TICK, || AutopilotMsg::Tick);
        tracing::info!(connection = %args.config.connection, "autopilot bridge started");
        Ok(AutopilotState {
            vehicle: args.vehicle,
            handle: args.handle,
            conn,
            reader,
            ticker,
            alarms: args.alarms,
            panels: args.panels,
            last_panel_us: None,
            was_connected: None,
            battery_alarm: None,
            sent: args.sent,
        })
    }

    async fn handle(
        &self,
        myself: ActorRef<Self::Msg>,
        msg: Self::Msg,
        state: &mut Self::State,
    ) -> Result<(), ActorProcessingErr> {
        let now = monotonic_us();
        let out = match msg {
            AutopilotMsg::Frame(raw) => state.handle.with(|c| c.handle_raw(&raw, now)),
            AutopilotMsg::Tick => {
                let (out, link) = state.handle.with(|c| (c.tick(now), c.link_state(now)));
                state.update_alarm(&link);
                let battery = state.handle.inspect(|c| c.battery().status());
                state.update_battery_alarm(&battery);
                let due = state.last_panel_us.is_none_or(|t| now.saturating_sub(t) >= PANEL_PERIOD_US);
                if let (Some(panels), true) = (&state.panels, due) {
                    state.last_panel_us = Some(now);
                    panels.publish(PANEL, &state.handle.inspect(|c| c.vehicle_state(now)));
                }
                out
            }
            AutopilotMsg::Task(task) if task.scout == state.vehicle => {
                state.handle.with(|c| c.set_task(task, now));
                Vec::new()
            }
            AutopilotMsg::Task(_) => Vec::new(),
            AutopilotMsg::ReaderFailed(e) => {
                tracing::error!(%e, "MAVLink receive failed");
                myself.stop(Some(format!("MAVLink receive failed: {e}")));
                Vec::new()
            }
        };
        send_all(&state.conn, out, &state.sent).await;
        Ok(())
    }

    async fn post_stop(&self, _myself: ActorRef<Self::Msg>, state: &mut Self::State) -> Result<(), ActorProcessingErr> {
        state.reader.abort();
        state.ticker.abort();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::battery::{BatteryConfig, BatteryWatch};

    #[test]
    fn the_battery_alarm_is_raised_only_once_the_charge_is_low() {
        let mut w = BatteryWatch::new(BatteryConfig::default());
        assert_eq!(battery_alarm(&w.status()), None);
        w.on_remaining(20, 0);
        assert_eq!(battery_alarm(&w.status()), None, "dipping is not yet low");
        w.tick(3_000_000, Some((true, 6 << 16)));
        let (severity, message) = battery_alarm(&w.status()).unwrap();
        assert_eq!(severity, Severity::Critical);
        assert!(message.starts_with("battery 20 % (return at 25 %)"), "{message}");
        w.on_command_ack(
            mavlink::dialects::common::MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH,
            mavlink::dialects::common::MavResult::MAV_RESULT_ACCEPTED,
        );
        let (severity, message) = battery_alarm(&w.status()).unwrap();
        assert_eq!(severity, Severity::Warning);
        assert!(message.contains("returning to launch"), "{message}");
    }
}
