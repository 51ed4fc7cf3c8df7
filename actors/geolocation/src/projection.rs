//! Pixel → ground: the undistorted ray, rotated through the camera mount and the vehicle's
//! attitude into the fleet's ENU frame, intersected with flat ground at the height above
//! ground (DESIGN.md §6). The ground is assumed flat and level under the camera: the height
//! above ground at the vehicle is the height everywhere in view.
//!
//! Frames: the camera's optical frame (x right in the image, y down, z out of the lens), the
//! body FLU (x forward, y left, z up), and fleet ENU; the attitude is body FLU → ENU, as the
//! autopilot bridge gives it. PX4's own convention (body FRD → NED) converts with
//! [`attitude_from_ned`].

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::calibration::CameraModel;

/// How the camera sits on the body: a rotation from the nadir mount (looking straight down,
/// the top of the image toward the nose), as roll, pitch and yaw in the body's FRD axes,
/// degrees. `pitch_deg = 30` looks 30° ahead of nadir; `yaw_deg = 90` turns the top of the
/// image to the right wing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mount {
    /// Rotation about the body's forward axis, degrees.
    pub roll_deg: f64,
    /// Rotation about the body's right axis (positive: toward the nose), degrees.
    pub pitch_deg: f64,
    /// Rotation about the body's down axis, degrees.
    pub yaw_deg: f64,
}

/// FRD ↔ FLU (and NED ↔ a down-flipped frame): a 180° turn about x.
fn flip_yz() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
}

/// ENU from NED: swap north and east, negate down.
fn enu_from_ned() -> Matrix3<f64> {
    Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

impl Mount {
    /// The rotation taking optical-frame vectors into the body FLU frame.
    pub fn body_from_optical(&self) -> Rotation3<f64> {
        // Nadir: image right = body right (−y FLU), image down = body backward (−x), lens
        // axis = body down (−z).
        let nadir = Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let extra_frd = Rotation3::from_euler_angles(
            self.roll_deg.to_radians(),
            self.pitch_deg.to_radians(),
            self.yaw_deg.to_radians(),
        );
        let c = flip_yz();
        let extra_flu = c * extra_frd.matrix() * c;
        Rotation3::from_matrix_unchecked(extra_flu * nadir)
    }
}

/// PX4's attitude (body FRD → NED) as the body FLU → ENU attitude geolocation uses.
pub fn attitude_from_ned(frd_to_ned: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let m = enu_from_ned() * frd_to_ned.to_rotation_matrix().matrix() * flip_yz();
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Roll and pitch of a body FLU → ENU attitude in the aerospace convention (FRD → NED,
/// ZYX), degrees.
pub fn roll_pitch_deg(attitude: &UnitQuaternion<f64>) -> (f64, f64) {
    let m = enu_from_ned().transpose() * attitude.to_rotation_matrix().matrix() * flip_yz();
    let (roll, pitch, _) = Rotation3::from_matrix_unchecked(m).euler_angles();
    (roll.to_degrees(), pitch.to_degrees())
}

/// Where the camera was when the frame was taken.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraPose {
    /// Body FLU → ENU.
    pub attitude: UnitQuaternion<f64>,
    /// The camera's position, fleet ENU, metres.
    pub position_enu_m: Vector3<f64>,
    /// Height above the ground under the camera, metres.
    pub height_above_ground_m: f64,
}

/// Pixels to ground points for one camera.
#[derive(Debug, Clone)]
pub struct Projector {
    camera: CameraModel,
    body_from_optical: Rotation3<f64>,
}

/// Rays closer to the horizon than this (the ENU z of the unit ray) never meet the ground.
const MIN_DOWN: f64 = 1e-3;

impl Projector {
    /// A projector for `camera` mounted as `mount`.
    pub fn new(camera: CameraModel, mount: &Mount) -> Self {
        Self { camera, body_from_optical: mount.body_from_optical() }
    }

    /// The camera model.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The unit ray through pixel (u, v), in ENU, for a body at `attitude`.
    pub fn ray_enu(&self, u: f64, v: f64, attitude: &UnitQuaternion<f64>) -> Option<Vector3<f64>> {
        let (x, y) = self.camera.undistort(u, v)?;
        let optical = Vector3::new(x, y, 1.0).normalize();
        Some(attitude * (self.body_from_optical * optical))
    }

    /// The ground point (east, north) under pixel (u, v) seen from `pose`, and the ray's
    /// angle from the vertical, radians. `None` when the ray does not point down or the
    /// height is not positive.
    pub fn ground(&self, u: f64, v: f64, pose: &CameraPose) -> Option<(Vector3<f64>, f64)> {
        let h = pose.height_above_ground_m;
        if !(h.is_finite() && h > 0.0) {
            return None;
        }
        let d = self.ray_enu(u, v, &pose.attitude)?;
        if d.z > -MIN_DOWN {
            return None;
        }
        let t = h / -d.z;
        let p = pose.position_enu_m + d * t;
        let off_nadir = (-d.z).clamp(-1.0, 1.0).acos();
        Some((Vector3::new(p.x, p.y, pose.position_enu_m.z - h), off_nadir))
    }
}
