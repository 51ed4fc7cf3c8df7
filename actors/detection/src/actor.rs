//! The detection shell: a supervised actor in the vehicle's tree that owns the detector's
//! child process and drives it frame after frame.
//!
//! It loads and warms the model (the vehicle's readiness waits for it), then asks for the
//! newest frame's detections in a loop and hands each result to the role's sink. A model
//! or library that cannot be loaded is an alarm with its cause, retried every
//! `retry_s`, while the rest of the vehicle runs on; the process dying (a crash inside
//! ONNX Runtime) or hanging past its deadline fails this actor, and the supervisor
//! restarts it with a fresh process.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::isolation::{failure, fatal, CallFailure, ExitReport, IsolatedClient, ProcessChildArgs};
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, OsPid, PanelBoard, Readiness, RestartType, Severity};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use serde::Serialize;

use crate::config::DetectionConfig;
use crate::host::CHILD_NAME;
use crate::protocol::{self, FrameDetections, ModelSummary, Reply, Request};

/// Where each frame's detections go (the role's next step: georeferencing, the link).
pub type DetectionSink = Arc<dyn Fn(&FrameDetections) + Send + Sync>;

/// How long one request waits for a camera frame.
const FRAME_WAIT: Duration = Duration::from_millis(500);
/// The alarm raised while the detector cannot load its model or library.
pub const UNAVAILABLE_ALARM: &str = "detection/unavailable";
/// Inference times kept for the p99.
const WINDOW: usize = 512;

/// Messages of the detection actor.
#[derive(Debug)]
pub enum DetectionMsg {
    /// Do the next thing: warm up, or detect on the next frame.
    Step,
    /// The process ended (from its watcher).
    Exited(ExitReport),
}

/// Counters shown in `glide status`; kept across restarts.
#[derive(Debug, Clone, Default)]
pub struct DetectionCounters {
    /// Camera frames the detector saw or skipped.
    pub frames_in: Arc<AtomicU64>,
    /// Frames detected on.
    pub processed: Arc<AtomicU64>,
    /// Frames skipped (the newest is always taken).
    pub skipped: Arc<AtomicU64>,
}

/// Everything one incarnation needs.
#[derive(Clone)]
pub struct DetectionArgs {
    /// The child process.
    pub process: ProcessChildArgs,
    /// The detector's config (deadlines; the child reads the rest itself).
    pub config: DetectionConfig,
    /// Where results go.
    pub sink: DetectionSink,
    /// Held until the detector is warm.
    pub readiness: Readiness,
    /// Status counters.
    pub counters: DetectionCounters,
    /// How long after a failed load to try again.
    pub retry: Duration,
}

/// The `detection` child: a process-isolated detector driven by [`DetectionActor`].
pub fn child(args: DetectionArgs) -> ChildSpec {
    args.readiness.hold(CHILD_NAME);
    let c = args.counters.clone();
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        let ctx_args = (args.clone(), Some(ctx.os_pid()), ctx.alarms().clone(), ctx.panels().clone());
        Ok((DetectionActor, ctx_args))
    })
    .as_process()
    .with_counter("frames_in", c.frames_in)
    .with_counter("processed", c.processed)
    .with_counter("skipped", c.skipped)
}

/// What `glide status` shows under `detection`.
#[derive(Debug, Clone, Serialize)]
struct Panel {
    state: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    provider: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    model: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sha256: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    input_size: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    runtime: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    warmup_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inference_ms_last: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inference_ms_p99: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    last_detections: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// The actor (stateless; see [`DetectionState`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct DetectionActor;

/// One incarnation's state.
pub struct DetectionState {
    client: IsolatedClient,
    args: DetectionArgs,
    alarms: AlarmBoard,
    panels: PanelBoard,
    model: Option<ModelSummary>,
    inference_us: VecDeque<u32>,
    last: Option<FrameDetections>,
    state: &'static str,
    error: Option<String>,
}

impl DetectionState {
    fn panel(&self) -> Panel {
        let m = self.model.as_ref();
        let ms = |us: u32| f64::from(us) / 1e3;
        let p99 = (!self.inference_us.is_empty()).then(|| {
            let mut v: Vec<u32> = self.inference_us.iter().copied().collect();
            v.sort_unstable();
            ms(v[((v.len() - 1) as f64 * 0.99).round() as usize])
        });
        Panel {
            state: self.state,
            provider: m.map(|m| m.provider.as_str()),
            model: m.map(|m| m.model.clone()),
            sha256: m.map(|m| m.sha256.clone()),
            input_size: m.map(|m| m.input_size),
            runtime: m.map(|m| m.runtime.clone()),
            warmup_ms: m.map(|m| m.warmup_ms),
            inference_ms_last: self.last.as_ref().map(|f| ms(f.times.inference_us)),
            inference_ms_p99: p99,
            last_detections: self.last.as_ref().map(|f| f.detections.len()),
            error: self.error.clone(),
        }
    }

    fn publish(&self) {
        self.panels.publish(CHILD_NAME, &self.panel());
    }

    fn on_frame(&mut self, f: FrameDetections) {
        let c = &self.args.counters;
        c.processed.fetch_add(1, Ordering::Relaxed);
        c.skipped.fetch_add(f.skipped, Ordering::Relaxed);
        c.frames_in.fetch_add(1 + f.skipped, Ordering::Relaxed);
        if self.inference_us.len() == WINDOW {
            self.inference_us.pop_front();
        }
        self.inference_us.push_back(f.times.inference_us);
        (self.args.sink)(&f);
        self.last = Some(f);
        self.state = "running";
        self.error = None;
        self.publish();
    }
}

impl Actor for DetectionActor {
    type Msg = DetectionMsg;
    type State = DetectionState;
    type Arguments = (DetectionArgs, Option<OsPid>, AlarmBoard, PanelBoard);

    async fn pre_start(
        &self,
        myself: ActorRef<DetectionMsg>,
        (args, os_pid, alarms, panels): Self::Arguments,
    ) -> Result<DetectionState, ActorProcessingErr> {
        let me = myself.clone();
        let on_exit = move |report| {
            let _ = me.cast(DetectionMsg::Exited(report));
        };
        let client = IsolatedClient::start(args.process.clone(), os_pid, on_exit).await?;
        myself.cast(DetectionMsg::Step)?;
        let state = DetectionState {
            client,
            args,
            alarms,
            panels,
            model: None,
            inference_us: VecDeque::with_capacity(WINDOW),
            last: None,
            state: "warming",
            error: None,
        };
        state.publish();
        Ok(state)
    }

    async fn handle(
        &self,
        myself: ActorRef<DetectionMsg>,
        msg: DetectionMsg,
        st: &mut DetectionState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            DetectionMsg::Exited(report) => Err(failure(&st.client, &report.to_string())),
            DetectionMsg::Step if st.model.is_none() => warm(&myself, st).await,
            DetectionMsg::Step => next(&myself, st).await,
        }
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<DetectionMsg>,
        st: &mut DetectionState,
    ) -> Result<(), ActorProcessingErr> {
        st.client.stop().await;
        Ok(())
    }
}

/// The outcome of a call: a reply, an error the process reported (it carries on), or a
/// failure of the process itself (this actor fails with it).
fn sort(st: &DetectionState, r: Result<Vec<u8>, CallFailure>) -> Result<Result<Reply, String>, ActorProcessingErr> {
    match r {
        Ok(bytes) => Ok(protocol::decode::<Reply>(&bytes)),
        Err(CallFailure::Actor(why)) => Ok(Err(why)),
        Err(other) => Err(failure(&st.client, &fatal(&other).unwrap_or_else(|| other.to_string()))),
    }
}

async fn warm(myself: &ActorRef<DetectionMsg>, st: &mut DetectionState) -> Result<(), ActorProcessingErr> {
    st.state = "warming";
    st.publish();
    let timeout = Duration::from_secs_f64(st.args.config.warmup_timeout_s);
    let r = st.client.call_within(&protocol::encode(&Request::Warm), timeout).await;
    match sort(st, r)? {
        Ok(Reply::Warm(m)) => {
            tracing::info!(
                model = %m.model, sha256 = %m.sha256, provider = m.provider.as_str(), input = m.input_size,
                warmup_ms = m.warmup_ms, runtime = %m.runtime, "detector warm"
            );
            st.alarms.clear(UNAVAILABLE_ALARM);
            st.args.readiness.release(CHILD_NAME);
            st.model = Some(m);
            st.error = None;
            st.state = "running";
            st.publish();
            myself.cast(DetectionMsg::Step)?;
        }
        Ok(other) => return Err(failure(&st.client, &format!("answered warm-up with {other:?}"))),
        Err(why) => {
            tracing::error!(cause = %why, retry_s = st.args.retry.as_secs_f64(), "detector unavailable");
            st.alarms.raise(UNAVAILABLE_ALARM, Severity::Warning, format!("detector unavailable: {why}"));
            st.state = "unavailable";
            st.error = Some(why);
            st.publish();
            myself.send_after(st.args.retry, || DetectionMsg::Step);
        }
    }
    Ok(())
}

async fn next(myself: &ActorRef<DetectionMsg>, st: &mut DetectionState) -> Result<(), ActorProcessingErr> {
    let wait_ms = FRAME_WAIT.as_millis() as u32;
    let timeout = FRAME_WAIT + Duration::from_secs_f64(st.args.config.frame_timeout_s);
    let r = st.client.call_within(&protocol::encode(&Request::Next { wait_ms }), timeout).await;
    match sort(st, r)? {
        Ok(Reply::Frame(f)) => st.on_frame(f),
        Ok(Reply::NoFrame) => {
            st.state = "no frames";
            st.publish();
        }
        Ok(other) => return Err(failure(&st.client, &format!("answered a frame request with {other:?}"))),
        Err(why) => {
            // A frame the detector cannot take (a layout it does not read): say so, go on.
            if st.error.as_deref() != Some(why.as_str()) {
                tracing::warn!(cause = %why, "frame not detected on");
            }
            st.error = Some(why);
            st.publish();
        }
    }
    myself.cast(DetectionMsg::Step)?;
    Ok(())
}
