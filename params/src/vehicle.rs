//! The ground vehicle's physical parameters, shared by the planner, the controller, the
//! drive-by-wire envelope and the simulator.

use serde::{Deserialize, Serialize};

use crate::{Validate, Validator};

/// GEM e6 defaults (DESIGN.md §1). Steering terms are road-wheel terms; `steering_ratio`
/// converts them to PACMOD's steering-wheel angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UgvParams {
    /// Speed limit, m/s.
    pub max_speed_mps: f64,
    /// Reverse speed limit, m/s.
    pub max_reverse_speed_mps: f64,
    /// Wheelbase, metres.
    pub wheelbase_m: f64,
    /// Largest road-wheel angle, degrees.
    pub max_road_wheel_angle_deg: f64,
    /// Road-wheel steering rate limit, degrees per second.
    pub max_steering_rate_dps: f64,
    /// Road-wheel steering acceleration limit, degrees per second squared.
    pub max_steering_accel_dps2: f64,
    /// Steering-wheel angle / road-wheel angle.
    pub steering_ratio: f64,
    /// Vehicle length, metres.
    pub length_m: f64,
    /// Vehicle width, metres.
    pub width_m: f64,
    /// Largest acceleration the speed loop asks for, m/s².
    pub max_accel_mps2: f64,
    /// Largest deceleration, m/s².
    pub max_decel_mps2: f64,
}

impl Default for UgvParams {
    fn default() -> Self {
        Self {
            max_speed_mps: 2.0,
            max_reverse_speed_mps: 1.0,
            wheelbase_m: 2.42,
            max_road_wheel_angle_deg: 30.0,
            max_steering_rate_dps: 40.0,
            max_steering_accel_dps2: 10.0,
            steering_ratio: 16.0,
            length_m: 3.6,
            width_m: 1.5,
            max_accel_mps2: 1.0,
            max_decel_mps2: 3.0,
        }
    }
}

impl UgvParams {
    /// Minimum turning radius of the rear axle centre, metres.
    pub fn min_turning_radius_m(&self) -> f64 {
        self.wheelbase_m / self.max_road_wheel_angle_deg.to_radians().tan()
    }

    /// Turning radius of the body centre (half a wheelbase ahead of the rear axle) with the
    /// road wheels at `road_wheel_angle_deg`, metres: √(R² + (wheelbase/2)²), R the rear
    /// axle's radius. At full lock it is larger than [`Self::min_turning_radius_m`] (GEM e6:
    /// 4.36 m against 4.19 m): a path for the body centre drawn at the rear axle's radius
    /// asks for more than full lock.
    pub fn centre_turning_radius_m(&self, road_wheel_angle_deg: f64) -> f64 {
        let rear = self.wheelbase_m / road_wheel_angle_deg.to_radians().tan();
        rear.hypot(self.wheelbase_m / 2.0)
    }

    /// The rear-axle pose of a body-centre pose (half a wheelbase behind it, same heading):
    /// the planner and the map work on the body centre, pure pursuit and the recovery's
    /// blocking area on the rear axle.
    pub fn rear_axle_of(&self, centre: glide_messages::Pose2) -> glide_messages::Pose2 {
        let (s, c) = centre.heading_rad.sin_cos();
        let a = self.wheelbase_m / 2.0;
        glide_messages::Pose2::new(centre.x - a * c, centre.y - a * s, centre.heading_rad)
    }
}

impl Validate for UgvParams {
    fn validate(&self, v: &mut Validator) {
        v.range("max_speed_mps", self.max_speed_mps, 0.0, 10.0);
        v.range("max_reverse_speed_mps", self.max_reverse_speed_mps, 0.0, 5.0);
        v.range("wheelbase_m", self.wheelbase_m, 0.5, 10.0);
        v.range("max_road_wheel_angle_deg", self.max_road_wheel_angle_deg, 1.0, 45.0);
        v.range("max_steering_rate_dps", self.max_steering_rate_dps, 0.1, 360.0);
        v.range("max_steering_accel_dps2", self.max_steering_accel_dps2, 0.1, 1000.0);
        v.range("steering_ratio", self.steering_ratio, 1.0, 40.0);
        v.range("length_m", self.length_m, 0.5, 20.0);
        v.range("width_m", self.width_m, 0.3, 5.0);
        v.range("max_accel_mps2", self.max_accel_mps2, 0.05, 10.0);
        v.range("max_decel_mps2", self.max_decel_mps2, 0.05, 10.0);
    }
}
