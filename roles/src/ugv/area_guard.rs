//! The operating area at the actuator: a command whose motion would carry the vehicle's
//! footprint out of the area brakes instead.

use glide_messages::local::ControlCommand;
use glide_messages::{Area, Point2, Pose2};
use glide_params::UgvParams;

/// Distance kept beyond the stopping distance, metres.
pub const AREA_MARGIN_M: f64 = 0.5;

/// The arc is checked this often, metres.
const STEP_M: f64 = 0.25;

/// Whether following `cmd` from the body-centre pose `centre` at `speed_mps` keeps the
/// footprint inside `area` until the vehicle could stop: the rear axle is moved along the
/// commanded road-wheel angle's arc, in the direction of travel, for the stopping distance
/// at `ugv.max_decel_mps2` plus [`AREA_MARGIN_M`], and every footprint corner must stay
/// inside. A standing vehicle commanded to stay still always passes.
pub fn stays_inside(area: &Area, ugv: &UgvParams, centre: Pose2, speed_mps: f64, cmd: &ControlCommand) -> bool {
    let v = if cmd.target_speed_mps.abs() > 1e-6 { cmd.target_speed_mps } else { speed_mps };
    if v.abs() < 1e-6 || (cmd.brake > 0.0 && cmd.target_speed_mps == 0.0) {
        return true;
    }
    let travel = v.abs().max(speed_mps.abs());
    let reach = travel * travel / (2.0 * ugv.max_decel_mps2.max(0.1)) + AREA_MARGIN_M;
    let sign = v.signum();
    let curvature = cmd.road_wheel_angle_rad.tan() / ugv.wheelbase_m;
    let mut rear = ugv.rear_axle_of(centre);
    let steps = (reach / STEP_M).ceil() as u32;
    for _ in 0..steps {
        let d = sign * STEP_M;
        let h = rear.heading_rad + d * curvature / 2.0;
        rear = Pose2::new(rear.x + d * h.cos(), rear.y + d * h.sin(), rear.heading_rad + d * curvature);
        if !footprint_inside(area, ugv, rear) {
            return false;
        }
    }
    true
}

/// `cmd`, or a brake (`brake` ratio, wheels held where they are) when it would leave
/// `area` ([`stays_inside`]).
pub fn keep_inside(
    area: &Area,
    ugv: &UgvParams,
    centre: Pose2,
    speed_mps: f64,
    cmd: ControlCommand,
    brake: f64,
) -> ControlCommand {
    if stays_inside(area, ugv, centre, speed_mps, &cmd) {
        cmd
    } else {
        ControlCommand { target_speed_mps: 0.0, brake, ..cmd }
    }
}

/// Whether every corner of the footprint around the rear-axle pose `rear` is inside.
fn footprint_inside(area: &Area, ugv: &UgvParams, rear: Pose2) -> bool {
    let (s, c) = rear.heading_rad.sin_cos();
    let a = ugv.wheelbase_m / 2.0;
    let (cx, cy) = (rear.x + a * c, rear.y + a * s);
    let (hl, hw) = (ugv.length_m / 2.0, ugv.width_m / 2.0);
    [(hl, hw), (hl, -hw), (-hl, hw), (-hl, -hw)]
        .into_iter()
        .all(|(u, w)| area.contains(Point2::new(cx + u * c - w * s, cy + u * s + w * c)))
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn area() -> Area {
        Area::rectangle(Point2::new(0.0, 0.0), Point2::new(60.0, 60.0)).unwrap()
    }

    fn drive(speed: f64, angle: f64) -> ControlCommand {
        ControlCommand { stamp_us: 7, target_speed_mps: speed, road_wheel_angle_rad: angle, brake: 0.0 }
    }

    #[test]
    fn a_command_toward_the_edge_brakes_and_one_away_from_it_passes() {
        let ugv = UgvParams::default();
        let near_east = Pose2::new(60.0 - ugv.length_m / 2.0 - 1.0, 30.0, 0.0);
        let braked = keep_inside(&area(), &ugv, near_east, 2.0, drive(2.0, 0.0), 0.7);
        assert_eq!((braked.target_speed_mps, braked.brake, braked.stamp_us), (0.0, 0.7, 7));
        let back = drive(-0.5, 0.0);
        assert_eq!(keep_inside(&area(), &ugv, near_east, 0.0, back, 0.7), back, "backing away from the edge");
        let west = Pose2::new(near_east.x, 30.0, std::f64::consts::PI);
        assert_eq!(keep_inside(&area(), &ugv, west, 2.0, drive(2.0, 0.0), 0.7), drive(2.0, 0.0));
        let middle = Pose2::new(30.0, 30.0, 0.0);
        assert_eq!(keep_inside(&area(), &ugv, middle, 2.0, drive(2.0, 0.3), 0.7), drive(2.0, 0.3));
    }

    #[test]
    fn the_faster_it_goes_the_farther_ahead_it_looks() {
        let ugv = UgvParams::default();
        // The front bumper 1.5 m from the east edge, heading east.
        let pose = Pose2::new(60.0 - ugv.length_m / 2.0 - 1.5, 30.0, 0.0);
        assert!(stays_inside(&area(), &ugv, pose, 0.5, &drive(0.5, 0.0)), "it can stop in time");
        assert!(!stays_inside(&area(), &ugv, pose, 3.0, &drive(3.0, 0.0)), "it cannot");
        // Parallel to the edge, a turn toward it leaves where a turn away does not.
        let along = Pose2::new(60.0 - ugv.width_m / 2.0 - 0.3, 30.0, std::f64::consts::FRAC_PI_2);
        let lock = ugv.max_road_wheel_angle_deg.to_radians();
        assert!(stays_inside(&area(), &ugv, along, 2.0, &drive(2.0, lock)), "left, away from the east edge");
        assert!(!stays_inside(&area(), &ugv, along, 2.0, &drive(2.0, -lock)), "right, into it");
    }

    proptest! {
        /// Anywhere, at any speed: a braking stop passes, and any other command either
        /// passes unchanged or becomes the guard's brake.
        #[test]
        fn commands_pass_or_brake(x in 1.0..59.0f64, y in 1.0..59.0f64, h in -3.2..3.2f64, v in -1.0..3.0f64) {
            let ugv = UgvParams::default();
            let pose = Pose2::new(x, y, h);
            prop_assert!(stays_inside(&area(), &ugv, pose, v.abs(), &ControlCommand::stop(0, 0.5)));
            let out = keep_inside(&area(), &ugv, pose, v.abs(), drive(v, 0.0), 0.7);
            prop_assert!(out == drive(v, 0.0) || (out.target_speed_mps == 0.0 && out.brake == 0.7));
        }
    }
}
