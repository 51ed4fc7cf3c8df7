//! The ground vehicle's plant: a kinematic bicycle model of the GEM e6 driven by what the
//! PACMOD actuators output (pedal ratios, steering-wheel angle, gear).

use glide_messages::geometry::{Point2, Pose2};
use glide_params::UgvParams;

use crate::geometry;

/// Acceleration at full accelerator pedal, m/s² (the e6's motor, on flat ground).
pub const FULL_THROTTLE_MPS2: f64 = 2.0;
/// Deceleration at full brake pedal, m/s².
pub const FULL_BRAKE_MPS2: f64 = 5.0;
/// Rolling resistance and drag as a deceleration, m/s² (a coasting cart stops in a few
/// seconds).
pub const ROLLING_DECEL_MPS2: f64 = 0.3;
/// The e6's top speed, m/s: the plant's own limit, far above the runtime's 2 m/s cap.
pub const TOP_SPEED_MPS: f64 = 11.0;

/// Which way the transmission drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gear {
    /// Parked: no motion.
    #[default]
    Park,
    /// Reverse.
    Reverse,
    /// Neutral: coasts.
    Neutral,
    /// Forward.
    Forward,
}

/// What the PACMOD actuators output this instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuation {
    /// Accelerator pedal ratio 0..1.
    pub accel: f64,
    /// Brake pedal ratio 0..1.
    pub brake: f64,
    /// Steering-wheel angle, radians, positive = left.
    pub steering_wheel_rad: f64,
    /// Gear.
    pub gear: Gear,
}

impl Actuation {
    /// What the simulated PACMOD's actuators apply, as the vehicle model's input (any gear
    /// but forward, low, reverse and neutral holds the vehicle as park does).
    pub fn of_pacmod(a: &glide_drive_by_wire::sim_pacmod::SimActuators) -> Self {
        use glide_drive_by_wire::codec::Gear as PacmodGear;
        Self {
            accel: a.accel,
            brake: a.brake,
            steering_wheel_rad: a.steering_wheel_rad,
            gear: match a.gear {
                Some(PacmodGear::Forward) | Some(PacmodGear::Low) => Gear::Forward,
                Some(PacmodGear::Reverse) => Gear::Reverse,
                Some(PacmodGear::Neutral) => Gear::Neutral,
                _ => Gear::Park,
            },
        }
    }
}

/// Kinematic bicycle model, reference point at the rear axle centre.
#[derive(Debug, Clone, PartialEq)]
pub struct BicycleModel {
    params: UgvParams,
    /// Rear-axle pose.
    pub pose: Pose2,
    /// Signed speed along the heading, m/s.
    pub speed_mps: f64,
    /// Road-wheel angle, radians.
    pub road_wheel_rad: f64,
    /// Distance travelled, metres.
    pub odometer_m: f64,
}

impl BicycleModel {
    /// At rest at `pose`.
    pub fn new(params: UgvParams, pose: Pose2) -> Self {
        Self { params, pose, speed_mps: 0.0, road_wheel_rad: 0.0, odometer_m: 0.0 }
    }

    /// The vehicle parameters.
    pub fn params(&self) -> &UgvParams {
        &self.params
    }

    /// Advance `dt` seconds under `act` (already slewed by the steering actuator).
    pub fn step(&mut self, dt: f64, act: &Actuation) {
        let max_wheel = self.params.max_road_wheel_angle_deg.to_radians();
        self.road_wheel_rad = (act.steering_wheel_rad / self.params.steering_ratio).clamp(-max_wheel, max_wheel);
        let drive = match act.gear {
            Gear::Forward => act.accel.clamp(0.0, 1.0) * FULL_THROTTLE_MPS2,
            Gear::Reverse => -act.accel.clamp(0.0, 1.0) * FULL_THROTTLE_MPS2,
            Gear::Neutral | Gear::Park => 0.0,
        };
        let resist = act.brake.clamp(0.0, 1.0) * FULL_BRAKE_MPS2 + ROLLING_DECEL_MPS2;
        let v = self.speed_mps + drive * dt;
        // Braking and drag oppose motion and never reverse it.
        let v = if v > 0.0 { (v - resist * dt).max(0.0) } else { (v + resist * dt).min(0.0) };
        let v = if act.gear == Gear::Park { 0.0 } else { v.clamp(-TOP_SPEED_MPS, TOP_SPEED_MPS) };
        let mean_v = 0.5 * (self.speed_mps + v);
        self.speed_mps = v;
        let yaw_rate = mean_v * self.road_wheel_rad.tan() / self.params.wheelbase_m;
        let h = self.pose.heading_rad + 0.5 * yaw_rate * dt;
        self.pose.x += mean_v * h.cos() * dt;
        self.pose.y += mean_v * h.sin() * dt;
        self.pose.heading_rad = wrap(self.pose.heading_rad + yaw_rate * dt);
        self.odometer_m += (mean_v * dt).abs();
    }

    /// The vehicle's footprint rectangle: from the rear overhang to the front bumper.
    pub fn footprint(&self) -> Vec<Point2> {
        let p = &self.params;
        // The rear axle sits about 0.6 m ahead of the rear bumper on a 3.6 m cart.
        // The axles sit symmetrically in the body: equal overhangs fore and aft.
        geometry::rectangle(self.centre(), p.length_m, p.width_m, self.pose.heading_rad)
    }

    /// The body's centre, midway between the axles: the reference point the planner and
    /// the map see (the planning window's dilation by the half-width is centred there, so
    /// the body's overhang is split evenly fore and aft) and the arrival check uses.
    pub fn centre(&self) -> Point2 {
        self.centre_pose().position()
    }

    /// [`BicycleModel::centre`] with the heading.
    pub fn centre_pose(&self) -> Pose2 {
        let (s, c) = self.pose.heading_rad.sin_cos();
        let a = self.params.wheelbase_m / 2.0;
        Pose2::new(self.pose.x + a * c, self.pose.y + a * s, self.pose.heading_rad)
    }
}

/// An angle wrapped to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drives_straight_and_brakes_to_rest() {
        let mut m = BicycleModel::new(UgvParams::default(), Pose2::new(0.0, 0.0, 0.0));
        let go = Actuation { accel: 0.5, gear: Gear::Forward, ..Default::default() };
        for _ in 0..100 {
            m.step(0.01, &go);
        }
        assert!(m.speed_mps > 0.5 && m.pose.x > 0.3 && m.pose.y.abs() < 1e-9);
        let stop = Actuation { brake: 1.0, gear: Gear::Forward, ..Default::default() };
        for _ in 0..100 {
            m.step(0.01, &stop);
        }
        assert_eq!(m.speed_mps, 0.0, "brakes never reverse the cart");
    }

    #[test]
    fn full_lock_circle_has_the_minimum_turning_radius() {
        let p = UgvParams::default();
        let r = p.min_turning_radius_m();
        let mut m = BicycleModel::new(p.clone(), Pose2::new(0.0, 0.0, 0.0));
        m.speed_mps = 1.0;
        let act =
            Actuation { accel: 0.0, brake: 0.0, steering_wheel_rad: 10.0 * p.steering_ratio, gear: Gear::Neutral };
        // Over a full circle at constant speed (no drag in this check: top the speed up).
        let mut max_y: f64 = 0.0;
        for _ in 0..30_000 {
            m.speed_mps = 1.0;
            m.step(0.001, &act);
            max_y = max_y.max(m.pose.y);
        }
        assert!((max_y - 2.0 * r).abs() < 0.05, "diameter {max_y} vs {}", 2.0 * r);
    }
}
