//! The geolocation shell: a supervised actor between the detector and the link. Each
//! frame's boxes meet the attitude, position and height interpolated at the frame's capture
//! time (the autopilot bridge's telemetry, on the companion's monotonic clock) and the GNSS
//! fix; the core's reports go out over the link, stamped in UTC. Telemetry describes an
//! instant some milliseconds after it happened, so a frame newer than the latest attitude
//! and position waits for them (`telemetry_wait_s`) before it is projected.
//!
//! A restart starts the consensus afresh (a victim seen three more times is reported again,
//! which the ground vehicle's victim list merges); the sequence numbers keep counting.
//!
//! When the vehicle records, the shell shows its flight recorder each start of the core,
//! each frame it hands the core with the reports, and the core's state when the recorder
//! asks for a keyframe ([`crate::record`]).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime};

use glide_autopilot::actor::AutopilotHandle;
use glide_autopilot::clock::monotonic_us;
use glide_messages::wire::Meta;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{unix_us, ChildSpec, PanelBoard, RestartType};
use glide_runtime::tap::{self, CoreTap};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use serde::Serialize;

use crate::calibration::CameraModel;
use crate::config::{GeolocationConfig, GnssFix};
use crate::geolocator::{GeoReport, Geolocator, PixelBox};
use crate::projection::CameraPose;
use crate::record::{FrameInput, GeoSetup, GeoState};
use crate::wire::{capture_us, to_wire};

/// The child's name in the tree (`uav-*/geolocation`).
pub const CHILD_NAME: &str = "geolocation";

/// One frame's boxes.
#[derive(Debug, Clone)]
pub struct GeoInput {
    /// The camera's frame counter.
    pub frame_id: u64,
    /// Capture time, microseconds of CLOCK_MONOTONIC (the camera's stamp).
    pub capture_us: u64,
    /// The boxes.
    pub boxes: Vec<PixelBox>,
}

/// Messages of the geolocation actor.
#[derive(Debug)]
pub enum GeolocationMsg {
    /// A frame's detections.
    Frame(GeoInput),
    /// Look again whether the telemetry of the held frames has arrived.
    Retry,
}

/// Frames held for their telemetry at most; an older one is projected at once.
const MAX_HELD: usize = 8;

/// How often held frames look for their telemetry.
const RETRY: Duration = Duration::from_millis(5);

/// Counters shown in `glide status`; kept across restarts.
#[derive(Debug, Clone, Default)]
pub struct GeoShellCounters {
    /// Frames admitted by the gates.
    pub frames: Arc<AtomicU64>,
    /// Frames dropped by a gate (tilt, fix, height).
    pub dropped: Arc<AtomicU64>,
    /// Frames with no telemetry for their capture time.
    pub no_pose: Arc<AtomicU64>,
    /// Frames that waited for the telemetry of their capture instant.
    pub waited: Arc<AtomicU64>,
    /// Victims reported.
    pub victims: Arc<AtomicU64>,
    /// Obstacle footprints reported.
    pub obstacles: Arc<AtomicU64>,
    /// Messages the link refused.
    pub link_refused: Arc<AtomicU64>,
}

/// What one incarnation is started with.
#[derive(Clone)]
pub struct GeolocationArgs {
    /// The `[geolocation]` section.
    pub config: GeolocationConfig,
    /// The camera (from `[camera]`).
    pub camera: CameraModel,
    /// The autopilot bridge's telemetry.
    pub autopilot: AutopilotHandle,
    /// Where reports go.
    pub link: SharedLink,
    /// This boot of the process (the messages' `boot_epoch`).
    pub boot_epoch: u64,
    /// Sequence numbers of this boot, across restarts.
    pub seq: Arc<AtomicU64>,
    /// Status counters.
    pub counters: GeoShellCounters,
    /// Shown each start and each step of the core, and its state when it asks, when the
    /// vehicle records.
    pub tap: CoreTap<FrameInput, GeoReport, GeoState>,
}

/// The `geolocation` child.
pub fn child(args: GeolocationArgs) -> ChildSpec {
    let c = args.counters.clone();
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok((GeolocationActor, (args.clone(), ctx.panels().clone())))
    })
    .with_counter("frames", c.frames)
    .with_counter("dropped", c.dropped)
    .with_counter("no_pose", c.no_pose)
    .with_counter("waited", c.waited)
    .with_counter("victims", c.victims)
    .with_counter("obstacles", c.obstacles)
    .with_counter("link_refused", c.link_refused)
}

/// The actor.
#[derive(Debug, Clone, Copy, Default)]
pub struct GeolocationActor;

/// One incarnation's state.
pub struct GeolocationState {
    args: GeolocationArgs,
    core: Geolocator,
    panels: PanelBoard,
    last_drop: Option<String>,
    last_victim: Option<LastVictim>,
    held: VecDeque<GeoInput>,
    retry_pending: bool,
    /// The frame id of the front frame once it has been counted as waiting.
    waiting_on: Option<u64>,
}

/// The newest victim report, for the operator.
#[derive(Debug, Clone, Copy, Serialize)]
struct LastVictim {
    /// Fleet ENU, metres.
    east_m: f64,
    north_m: f64,
    uncertainty_m: f64,
    hits: u16,
}

#[derive(Serialize)]
struct Panel<'a> {
    candidates: usize,
    reported: usize,
    held: usize,
    last_drop: Option<&'a str>,
    last_victim: Option<LastVictim>,
}

impl Actor for GeolocationActor {
    type Msg = GeolocationMsg;
    type State = GeolocationState;
    type Arguments = (GeolocationArgs, PanelBoard);

    async fn pre_start(
        &self,
        _myself: ActorRef<GeolocationMsg>,
        (args, panels): Self::Arguments,
    ) -> Result<GeolocationState, ActorProcessingErr> {
        let core = GeoSetup { geolocation: args.config.clone(), camera: args.camera }.build();
        tap::started(&args.tap, glide_runtime::clock::monotonic_us());
        Ok(GeolocationState {
            args,
            core,
            panels,
            last_drop: None,
            last_victim: None,
            held: VecDeque::new(),
            retry_pending: false,
            waiting_on: None,
        })
    }

    async fn handle(
        &self,
        myself: ActorRef<GeolocationMsg>,
        msg: GeolocationMsg,
        st: &mut GeolocationState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            GeolocationMsg::Frame(input) => st.held.push_back(input),
            GeolocationMsg::Retry => st.retry_pending = false,
        }
        st.drain(&myself);
        Ok(())
    }
}

impl GeolocationState {
    /// Project the held frames whose telemetry has arrived (or that waited long enough),
    /// oldest first; look again shortly when one is still waiting.
    fn drain(&mut self, myself: &ActorRef<GeolocationMsg>) {
        let wait_us = (self.args.config.telemetry_wait_s * 1e6) as u64;
        while let Some(front) = self.held.front() {
            let capture = front.capture_us;
            let (attitude, position) = self.args.autopilot.inspect(|c| c.telemetry().latest_stamps());
            let covered = attitude.zip(position).is_some_and(|(a, p)| a.min(p) >= capture);
            let waited = monotonic_us().saturating_sub(capture) >= wait_us;
            if !(covered || waited || self.held.len() > MAX_HELD) {
                if self.waiting_on != Some(front.frame_id) {
                    self.waiting_on = Some(front.frame_id);
                    self.args.counters.waited.fetch_add(1, Ordering::Relaxed);
                }
                if !self.retry_pending {
                    self.retry_pending = true;
                    myself.send_after(RETRY, || GeolocationMsg::Retry);
                }
                break;
            }
            let input = self.held.pop_front().expect("front exists");
            self.on_frame(input);
        }
    }

    fn on_frame(&mut self, input: GeoInput) {
        let a = &self.args;
        let Ok(pose) = a.autopilot.pose_at(input.capture_us) else {
            a.counters.no_pose.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let fix = a.autopilot.inspect(|c| c.gnss_fix_type()).map_or(GnssFix::None, GnssFix::from_mavlink);
        let frame = FrameInput {
            capture_us: input.capture_us,
            pose: CameraPose {
                attitude: pose.attitude,
                position_enu_m: pose.position_enu_m,
                height_above_ground_m: pose.height_above_ground_m,
            },
            height_from_range: pose.height_from_range,
            fix,
            boxes: input.boxes,
        };
        // The tap's times are the runtime's clock, as every shell's.
        let (core, step_us) = (&mut self.core, glide_runtime::clock::monotonic_us());
        let (result, reports) = tap::step(&a.tap, step_us, frame, |frame, emit| core.step(&frame, emit));
        tap::keyframe(&a.tap, step_us, || self.core.snapshot());
        match result {
            Ok(()) => {
                a.counters.frames.fetch_add(1, Ordering::Relaxed);
            }
            Err(why) => {
                a.counters.dropped.fetch_add(1, Ordering::Relaxed);
                self.last_drop = Some(format!("frame {}: {why:?}", input.frame_id));
            }
        }
        let (now_us, now_unix) = (monotonic_us(), unix_us(SystemTime::now()));
        for r in &reports {
            match r {
                GeoReport::Victim { position, uncertainty_m, hits, .. } => {
                    self.last_victim = Some(LastVictim {
                        east_m: position.x,
                        north_m: position.y,
                        uncertainty_m: *uncertainty_m,
                        hits: *hits,
                    });
                    tracing::info!(
                        east_m = position.x,
                        north_m = position.y,
                        uncertainty_m,
                        hits,
                        "victim georeferenced"
                    );
                    a.counters.victims.fetch_add(1, Ordering::Relaxed)
                }
                GeoReport::Obstacle { .. } => a.counters.obstacles.fetch_add(1, Ordering::Relaxed),
                GeoReport::Observed { .. } => 0,
            };
            let age_us = now_us.saturating_sub(capture_us(r));
            let meta = Meta {
                source: a.link.vehicle(),
                boot_epoch: a.boot_epoch,
                seq: a.seq.fetch_add(1, Ordering::Relaxed) + 1,
                stamp_us: now_unix.saturating_sub(age_us),
            };
            if let Err(e) = a.link.send(to_wire(r, meta)) {
                a.counters.link_refused.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(error = %e, "link refused a geolocation report");
            }
        }
        let c = self.core.consensus().candidates();
        self.panels.publish(
            CHILD_NAME,
            &Panel {
                candidates: c.len(),
                reported: c.iter().filter(|c| c.reported).count(),
                held: self.held.len(),
                last_drop: self.last_drop.as_deref(),
                last_victim: self.last_victim,
            },
        );
    }
}
