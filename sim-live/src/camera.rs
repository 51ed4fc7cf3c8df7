//! The `camera-sim` child of a UAV under `--simulate`: the simulator's rendered nadir camera
//! (`glide_sim::camera`, which shares no code with geolocation) publishing into the vehicle's
//! camera service, as a real camera driver would. Each frame is drawn from the airframe's
//! *true* pose at that instant, which the `px4-sim` child shares through an [`AirframeTap`],
//! and stamped with the host's CLOCK_MONOTONIC at that instant.
//!
//! Victims are red squares and obstacles green, the targets model (a)
//! (`models/squares-640.onnx`) detects; the victim squares are drawn along the airframe's
//! heading and a tilted frame's skewed targets are filled out to their boxes, where a trained
//! detector would box them itself. The renderer is an ideal pinhole: a `[camera]` with lens
//! distortion is drawn without it (logged at start).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glide_autopilot::clock::monotonic_us;
use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ShmConfig, ShmNode};
use glide_runtime::supervisor::{ChildSpec, RestartType};
use glide_sim::camera::{box_targets, render_oriented, RenderCamera, TruePose};
use glide_sim::World;
use ractor::{Actor, ActorProcessingErr, ActorRef};

/// The child's name (`uav-*/camera-sim`).
pub const CHILD_NAME: &str = "camera-sim";

/// Where the simulated airframe truly is, written by `px4-sim` at every model step.
pub type AirframeTap = Arc<Mutex<Option<TruePose>>>;

/// A new, empty tap.
pub fn airframe_tap() -> AirframeTap {
    Arc::new(Mutex::new(None))
}

/// What the rendered camera is made of.
#[derive(Debug, Clone)]
pub struct RenderedCamera {
    /// The world it looks at.
    pub world: World,
    /// The pinhole (from the vehicle's `[camera]`).
    pub camera: RenderCamera,
    /// The vehicle's shared-memory services.
    pub shm: ShmConfig,
    /// Frames per second.
    pub rate_hz: f64,
    /// A victim's side on the ground, metres.
    pub victim_size_m: f64,
}

/// The `camera-sim` child: renders `setup` from the pose in `tap`.
pub fn camera_child(setup: RenderedCamera, tap: AirframeTap) -> ChildSpec {
    let frames = Arc::new(AtomicU64::new(0));
    let counter = frames.clone();
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((CameraSim, (setup.clone(), tap.clone(), frames.clone())))
    })
    .with_counter("frames", counter)
}

struct CameraSim;

/// The rendering thread and its stop flag.
struct Running {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Actor for CameraSim {
    type Msg = String;
    type State = Running;
    type Arguments = (RenderedCamera, AirframeTap, Arc<AtomicU64>);

    async fn pre_start(
        &self,
        myself: ActorRef<String>,
        (setup, tap, frames): Self::Arguments,
    ) -> Result<Running, ActorProcessingErr> {
        let node = ShmNode::open("glide-camera-sim", Duration::from_millis(500))?;
        let publisher = ImagePublisher::camera(&node, &setup.shm)?;
        tracing::info!(
            service = publisher.service(),
            width = setup.camera.width,
            height = setup.camera.height,
            rate_hz = setup.rate_hz,
            "rendered camera publishing"
        );
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new().name("camera-sim".into()).spawn(move || {
            // The node lives as long as its publisher.
            let _node = node;
            if let Err(e) = render_loop(&setup, &tap, &publisher, &frames, &flag) {
                let _ = myself.cast(e);
            }
        })?;
        Ok(Running { stop, thread: Some(thread) })
    }

    async fn post_stop(&self, _myself: ActorRef<String>, st: &mut Running) -> Result<(), ActorProcessingErr> {
        st.stop.store(true, Ordering::Relaxed);
        if let Some(t) = st.thread.take() {
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<String>,
        why: String,
        _st: &mut Running,
    ) -> Result<(), ActorProcessingErr> {
        Err(format!("rendered camera: {why}").into())
    }
}

fn render_loop(
    setup: &RenderedCamera,
    tap: &AirframeTap,
    publisher: &ImagePublisher,
    frames: &AtomicU64,
    stop: &AtomicBool,
) -> Result<(), String> {
    let cam = setup.camera;
    let mut rgb = vec![0u8; cam.frame_len()];
    let period = Duration::from_secs_f64(1.0 / setup.rate_hz);
    let mut next = Instant::now();
    let mut id = 0u64;
    while !stop.load(Ordering::Relaxed) {
        next += period;
        // The pose and the stamp of the same instant: the exposure.
        let pose = *tap.lock().map_err(|_| "airframe tap poisoned".to_string())?;
        let capture_ns = monotonic_us() * 1000;
        if let Some(pose) = pose {
            let heading = {
                let nose = pose.attitude_flu_to_enu * nalgebra::Vector3::x();
                nose.y.atan2(nose.x)
            };
            render_oriented(&setup.world, &cam, &pose, setup.victim_size_m, heading, &mut rgb);
            box_targets(&mut rgb, cam.width, cam.height);
            id += 1;
            let header = ImageHeader {
                frame_id: id,
                capture_time_ns: capture_ns,
                width: cam.width,
                height: cam.height,
                stride: cam.width * 3,
                pixel_format: PixelFormat::Rgb8 as u32,
            };
            publisher.publish_copy(header, &rgb).map_err(|e| e.to_string())?;
            frames.fetch_add(1, Ordering::Relaxed);
        }
        match next.checked_duration_since(Instant::now()) {
            Some(wait) => std::thread::sleep(wait),
            // Rendering is slower than the rate: keep going from now, do not catch up.
            None => next = Instant::now(),
        }
    }
    Ok(())
}
