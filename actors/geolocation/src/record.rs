//! The geolocation core as a flight recording holds it: what the core is built from
//! ([`GeoSetup`]), each step's input ([`FrameInput`]), a recorded step ([`GeoStep`]) and
//! the core's state now and then ([`GeoKeyframe`]).
//!
//! The core reads no clock and nothing but its inputs, so a fresh core built from the same
//! setup and given the same frames in the same order ([`Geolocator::step`]) reports the
//! same, bit for bit on one target: that is what `glide replay` checks. A keyframe holds
//! the setup and what the core has learnt ([`GeoState`]), so a replay may start there
//! ([`GeoKeyframe::build`]).

use serde::{Deserialize, Serialize};

use crate::calibration::CameraModel;
use crate::config::{GeolocationConfig, GnssFix};
use crate::consensus::Candidate;
use crate::geolocator::{Dropped, GeoCounters, GeoFrame, GeoReport, Geolocator, PixelBox};
use crate::projection::{CameraPose, Projector};

/// What a geolocation core is built from: the `[geolocation]` settings and the camera model
/// itself (not the `[camera]` section, which may name a `camera_info` file: a recording
/// stands on its own).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeoSetup {
    /// The gates, consensus and mount settings.
    pub geolocation: GeolocationConfig,
    /// The camera's intrinsics and distortion.
    pub camera: CameraModel,
}

impl GeoSetup {
    /// A fresh core of this setup.
    pub fn build(&self) -> Geolocator {
        Geolocator::new(self.geolocation.clone(), Projector::new(self.camera, &self.geolocation.mount))
    }
}

/// One frame as the core is given it: a [`GeoFrame`] that owns its boxes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameInput {
    /// Capture time, microseconds of the vehicle's clock.
    pub capture_us: u64,
    /// Where the camera was at capture.
    pub pose: CameraPose,
    /// Whether the height came from the downward range sensor (else relative altitude).
    pub height_from_range: bool,
    /// The GNSS fix at capture.
    pub fix: GnssFix,
    /// The frame's detections.
    pub boxes: Vec<PixelBox>,
}

impl FrameInput {
    /// The frame as [`Geolocator::on_frame`] takes it.
    pub fn frame(&self) -> GeoFrame<'_> {
        GeoFrame {
            capture_us: self.capture_us,
            pose: self.pose,
            height_from_range: self.height_from_range,
            fix: self.fix,
            boxes: &self.boxes,
        }
    }
}

/// One recorded step: at `t_us` on the shell's clock the core was given `input` and
/// reported `outputs`, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeoStep {
    /// When the shell handed the frame over, microseconds.
    pub t_us: u64,
    /// The frame.
    pub input: FrameInput,
    /// What the core reported.
    pub outputs: Vec<GeoReport>,
}

/// What a geolocation core has learnt (its settings come from its [`GeoSetup`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeoState {
    /// The consensus candidates, reported or not, in the core's order.
    pub candidates: Vec<Candidate>,
    /// What the gates have done.
    pub counters: GeoCounters,
}

/// The core at one instant between two steps: its setup and its state. A core built from
/// it handles the steps recorded after it as the recorded one did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeoKeyframe {
    /// When, microseconds of the shell's clock (the time of the step just before it).
    pub t_us: u64,
    /// What the core is built from.
    pub setup: GeoSetup,
    /// What it had learnt.
    pub state: GeoState,
}

impl GeoKeyframe {
    /// A core of `setup` standing in this keyframe's state.
    pub fn build(&self, setup: &GeoSetup) -> Geolocator {
        let mut core = setup.build();
        core.restore(self.state.clone());
        core
    }
}

impl Geolocator {
    /// One frame: each report goes to `emit`, in order ([`Self::on_frame`]).
    pub fn step(&mut self, input: &FrameInput, emit: &mut dyn FnMut(GeoReport)) -> Result<(), Dropped> {
        let mut reports = Vec::new();
        let result = self.on_frame(&input.frame(), &mut reports);
        reports.into_iter().for_each(emit);
        result
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{UnitQuaternion, Vector3};

    use super::*;
    use crate::calibration::{Distortion, Intrinsics};
    use crate::geolocator::BoxKind;
    use crate::projection::attitude_from_ned;

    fn setup() -> GeoSetup {
        let intrinsics = Intrinsics { width: 640, height: 360, fx: 320.0, fy: 320.0, cx: 319.5, cy: 179.5 };
        GeoSetup {
            geolocation: GeolocationConfig::default(),
            camera: CameraModel::new(intrinsics, Distortion::None).unwrap(),
        }
    }

    /// A level frame over (10, 20) from 15 m with one victim box a little off centre.
    fn frame(capture_us: u64, yaw_deg: f64) -> FrameInput {
        let attitude = attitude_from_ned(&UnitQuaternion::from_euler_angles(0.01, -0.02, yaw_deg.to_radians()));
        FrameInput {
            capture_us,
            pose: CameraPose { attitude, position_enu_m: Vector3::new(10.0, 20.0, 15.0), height_above_ground_m: 15.0 },
            height_from_range: true,
            fix: GnssFix::Fix3d,
            boxes: vec![PixelBox { kind: BoxKind::Victim, score: 0.9, bbox: [300.0, 160.0, 330.0, 190.0] }],
        }
    }

    fn run(core: &mut Geolocator, frames: &[FrameInput]) -> Vec<Vec<GeoReport>> {
        frames
            .iter()
            .map(|f| {
                let mut out = Vec::new();
                core.step(f, &mut |r| out.push(r)).unwrap();
                out
            })
            .collect()
    }

    #[test]
    fn a_recorded_sequence_steps_a_fresh_core_to_the_same_reports() {
        let frames: Vec<FrameInput> = (0..5).map(|i| frame(1_000_000 + i * 100_000, 30.0 + i as f64)).collect();
        let recorded = run(&mut setup().build(), &frames);
        assert!(
            recorded[2].iter().any(|r| matches!(r, GeoReport::Victim { hits: 3, .. })),
            "the third hit confirms the victim: {recorded:?}"
        );
        // Through the recording's encoding (postcard) and back.
        let bytes = postcard::to_stdvec(&(setup(), &frames)).unwrap();
        let (setup_back, frames_back): (GeoSetup, Vec<FrameInput>) = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(frames_back, frames);
        assert_eq!(run(&mut setup_back.build(), &frames_back), recorded);
    }

    #[test]
    fn a_core_built_from_a_keyframe_goes_on_as_the_recorded_one() {
        let frames: Vec<FrameInput> = (0..5).map(|i| frame(1_000_000 + i * 100_000, 30.0)).collect();
        let mut live = setup().build();
        let before = run(&mut live, &frames[..2]);
        assert!(before.iter().flatten().all(|r| !matches!(r, GeoReport::Victim { .. })), "two hits: {before:?}");
        let kf = GeoKeyframe { t_us: 7, setup: setup(), state: live.snapshot() };
        let kf: GeoKeyframe = postcard::from_bytes(&postcard::to_stdvec(&kf).unwrap()).unwrap();
        let mut resumed = kf.build(&kf.setup);
        assert_eq!(resumed.snapshot(), live.snapshot());
        let (a, b) = (run(&mut live, &frames[2..]), run(&mut resumed, &frames[2..]));
        assert!(a[0].iter().any(|r| matches!(r, GeoReport::Victim { hits: 3, .. })), "{a:?}");
        assert_eq!(a, b, "the resumed core confirms the victim on the same frame");
        assert_eq!(live.snapshot(), resumed.snapshot());
        let fresh = run(&mut setup().build(), &frames[2..]);
        assert_ne!(fresh, a, "a fresh core would not: the keyframe carries the candidates");
    }

    #[test]
    fn a_changed_setting_changes_the_reports() {
        let frames: Vec<FrameInput> = (0..3).map(|i| frame(1_000_000 + i * 100_000, 30.0)).collect();
        let mut stricter = setup();
        stricter.geolocation.hits = 4;
        let (a, b) = (run(&mut setup().build(), &frames), run(&mut stricter.build(), &frames));
        assert_ne!(a[2], b[2], "with four hits needed the third frame confirms nothing");
        assert_eq!(a[..2], b[..2]);
    }
}
