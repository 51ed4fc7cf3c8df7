//! The camera shell: a supervised actor in a UAV's tree that runs the configured frame
//! source on a thread of its own, publishing into the vehicle's camera service.
//!
//! A source that cannot be opened (no device, an empty folder, another process already
//! publishing on the service) or that is lost while running is the alarm
//! [`UNAVAILABLE_ALARM`], and is opened again every `retry_s` while the rest of the vehicle
//! runs: a camera fault never escalates to the vehicle's safe state. Only a panic of the
//! thread fails the actor (and the supervisor restarts it). Frame ids keep counting across
//! reopenings and restarts, so the detector never sees them go back.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::shm::ShmConfig;
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, PanelBoard, RestartType, Severity};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use serde::Serialize;

use crate::pump::{Pump, PumpArgs, PumpEvent};
use crate::CameraSourceConfig;

/// The child's name in the tree (`uav-*/camera`).
pub const CHILD_NAME: &str = "camera";
/// The alarm raised while the source cannot be opened.
pub const UNAVAILABLE_ALARM: &str = "camera/unavailable";

/// Counters shown in `glide status`; kept across restarts.
#[derive(Debug, Clone, Default)]
pub struct CameraCounters {
    /// Frames published (also the last frame id: ids count from 1).
    pub frames: Arc<AtomicU64>,
    /// Frames the source announced but that could not be converted or published.
    pub errors: Arc<AtomicU64>,
    /// Frames the source lost or passed over (a driver's dropped frames, unreadable files).
    pub skipped: Arc<AtomicU64>,
}

/// Everything one incarnation needs.
#[derive(Debug, Clone)]
pub struct CameraArgs {
    /// The source (any kind but `external`).
    pub source: CameraSourceConfig,
    /// The vehicle's shared memory: the camera service's name and sizes.
    pub shm: ShmConfig,
    /// The iceoryx2 node the publisher is made on (`glide-<vehicle>-camera`).
    pub node_name: String,
    /// Status counters.
    pub counters: CameraCounters,
}

/// The `camera` child.
pub fn child(args: CameraArgs) -> ChildSpec {
    let c = args.counters.clone();
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok((CameraActor, (args.clone(), ctx.alarms().clone(), ctx.panels().clone())))
    })
    .with_counter("frames", c.frames)
    .with_counter("errors", c.errors)
    .with_counter("skipped", c.skipped)
}

/// Messages of the camera actor.
#[derive(Debug)]
pub enum CameraMsg {
    /// Open the source (first start, and each retry).
    Open,
    /// What the thread of attempt `.0` reports.
    Event(u64, PumpEventMsg),
}

/// What the source's thread reports (see [`CameraMsg::Event`]).
#[derive(Debug)]
pub struct PumpEventMsg(PumpEvent);

/// What `glide status` shows under `camera`.
#[derive(Debug, Clone, Serialize)]
struct Panel {
    state: &'static str,
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    source: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    service: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// The actor (stateless; see [`CameraState`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct CameraActor;

/// One incarnation's state.
pub struct CameraState {
    args: CameraArgs,
    alarms: AlarmBoard,
    panels: PanelBoard,
    pump: Option<Pump>,
    /// Which attempt to open the source is current (events of older ones are stale).
    attempt: u64,
    panel: Panel,
}

impl CameraState {
    fn set(&mut self, state: &'static str, error: Option<String>) {
        self.panel.state = state;
        self.panel.error = error;
        self.panels.publish(CHILD_NAME, &self.panel);
    }

    fn retry(&self) -> Duration {
        Duration::from_secs_f64(self.args.source.retry_s)
    }
}

impl Actor for CameraActor {
    type Msg = CameraMsg;
    type State = CameraState;
    type Arguments = (CameraArgs, AlarmBoard, PanelBoard);

    async fn pre_start(
        &self,
        myself: ActorRef<CameraMsg>,
        (args, alarms, panels): Self::Arguments,
    ) -> Result<CameraState, ActorProcessingErr> {
        let panel =
            Panel { state: "opening", kind: args.source.kind.as_str(), source: None, service: None, error: None };
        myself.cast(CameraMsg::Open)?;
        let st = CameraState { args, alarms, panels, pump: None, attempt: 0, panel };
        st.panels.publish(CHILD_NAME, &st.panel);
        Ok(st)
    }

    async fn handle(
        &self,
        myself: ActorRef<CameraMsg>,
        msg: CameraMsg,
        st: &mut CameraState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            CameraMsg::Open => open(&myself, st).await?,
            CameraMsg::Event(attempt, PumpEventMsg(event)) if attempt == st.attempt => on_event(&myself, st, event)?,
            CameraMsg::Event(..) => {}
        }
        Ok(())
    }

    async fn post_stop(&self, _myself: ActorRef<CameraMsg>, st: &mut CameraState) -> Result<(), ActorProcessingErr> {
        if let Some(pump) = st.pump.take() {
            pump.stop().await;
        }
        Ok(())
    }
}

/// Start a thread that opens the source (the previous one, if any, is stopped first: the
/// service admits one publisher).
async fn open(myself: &ActorRef<CameraMsg>, st: &mut CameraState) -> Result<(), ActorProcessingErr> {
    if let Some(pump) = st.pump.take() {
        pump.stop().await;
    }
    st.attempt += 1;
    let attempt = st.attempt;
    let me = myself.clone();
    let args = PumpArgs {
        source: st.args.source.clone(),
        shm: st.args.shm.clone(),
        node_name: st.args.node_name.clone(),
        counters: st.args.counters.clone(),
    };
    st.pump = Some(Pump::start(args, move |e| {
        let _ = me.cast(CameraMsg::Event(attempt, PumpEventMsg(e)));
    })?);
    st.set("opening", None);
    Ok(())
}

fn on_event(myself: &ActorRef<CameraMsg>, st: &mut CameraState, event: PumpEvent) -> Result<(), ActorProcessingErr> {
    match event {
        PumpEvent::Opened { source, service } => {
            tracing::info!(source = %source, service = %service, "camera publishing");
            st.alarms.clear(UNAVAILABLE_ALARM);
            st.panel.source = Some(source);
            st.panel.service = Some(service);
            st.set("running", None);
        }
        PumpEvent::Unavailable(why) => {
            let retry = st.retry();
            tracing::error!(cause = %why, retry_s = retry.as_secs_f64(), "camera unavailable");
            st.alarms.raise(UNAVAILABLE_ALARM, Severity::Warning, format!("camera unavailable: {why}"));
            st.set("unavailable", Some(why));
            myself.send_after(retry, || CameraMsg::Open);
        }
        PumpEvent::Finished => {
            tracing::info!(frames = st.args.counters.frames.load(Ordering::Relaxed), "camera source finished");
            st.set("finished", None);
        }
        PumpEvent::Panicked(why) => return Err(format!("the camera thread panicked: {why}").into()),
    }
    Ok(())
}
