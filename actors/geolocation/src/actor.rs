//! The geolocation shell: a supervised actor between the detector and the link. Each
//! frame's boxes meet the attitude, position and height interpolated at the frame's capture
//! time (the autopilot bridge's telemetry, on the companion's monotonic clock) and the GNSS
//! fix; the core's reports go out over the link, stamped in UTC.
//!
//! A restart starts the consensus afresh (a victim seen three more times is reported again,
//! which the ground vehicle's victim list merges); the sequence numbers keep counting.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::SystemTime;

use glide_autopilot::actor::AutopilotHandle;
use glide_autopilot::clock::monotonic_us;
use glide_messages::wire::Meta;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{unix_us, ChildSpec, PanelBoard, RestartType};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use serde::Serialize;

use crate::calibration::CameraModel;
use crate::config::{GeolocationConfig, GnssFix};
use crate::geolocator::{GeoFrame, GeoReport, Geolocator, PixelBox};
use crate::projection::{CameraPose, Projector};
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
}

/// Counters shown in `glide status`; kept across restarts.
#[derive(Debug, Clone, Default)]
pub struct GeoShellCounters {
    /// Frames admitted by the gates.
    pub frames: Arc<AtomicU64>,
    /// Frames dropped by a gate (tilt, fix, height).
    pub dropped: Arc<AtomicU64>,
    /// Frames with no telemetry for their capture time.
    pub no_pose: Arc<AtomicU64>,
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
    reports: Vec<GeoReport>,
    last_drop: Option<String>,
}

#[derive(Serialize)]
struct Panel<'a> {
    candidates: usize,
    reported: usize,
    last_drop: Option<&'a str>,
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
        let core = Geolocator::new(args.config.clone(), Projector::new(args.camera, &args.config.mount));
        Ok(GeolocationState { args, core, panels, reports: Vec::new(), last_drop: None })
    }

    async fn handle(
        &self,
        _myself: ActorRef<GeolocationMsg>,
        msg: GeolocationMsg,
        st: &mut GeolocationState,
    ) -> Result<(), ActorProcessingErr> {
        let GeolocationMsg::Frame(input) = msg;
        st.on_frame(input);
        Ok(())
    }
}

impl GeolocationState {
    fn on_frame(&mut self, input: GeoInput) {
        let a = &self.args;
        let Ok(pose) = a.autopilot.pose_at(input.capture_us) else {
            a.counters.no_pose.fetch_add(1, Ordering::Relaxed);
            return;
        };
        let fix = a.autopilot.inspect(|c| c.gnss_fix_type()).map_or(GnssFix::None, GnssFix::from_mavlink);
        let frame = GeoFrame {
            capture_us: input.capture_us,
            pose: CameraPose {
                attitude: pose.attitude,
                position_enu_m: pose.position_enu_m,
                height_above_ground_m: pose.height_above_ground_m,
            },
            height_from_range: pose.height_from_range,
            fix,
            boxes: &input.boxes,
        };
        self.reports.clear();
        match self.core.on_frame(&frame, &mut self.reports) {
            Ok(()) => {
                a.counters.frames.fetch_add(1, Ordering::Relaxed);
            }
            Err(why) => {
                a.counters.dropped.fetch_add(1, Ordering::Relaxed);
                self.last_drop = Some(format!("frame {}: {why:?}", input.frame_id));
            }
        }
        let (now_us, now_unix) = (monotonic_us(), unix_us(SystemTime::now()));
        for r in &self.reports {
            match r {
                GeoReport::Victim { .. } => a.counters.victims.fetch_add(1, Ordering::Relaxed),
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
                last_drop: self.last_drop.as_deref(),
            },
        );
    }
}
