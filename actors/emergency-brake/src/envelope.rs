//! The stopping envelope: where the cart's footprint goes, along the arc its command
//! steers, before it could stand still.
//!
//! Its length is the configured reaction distance plus the braking distance plus the
//! margin ([`EmergencyBrakeConfig::reach_m`]) at the speed the motion may reach before the
//! brake bites: the measured speed or, toward a faster command, that speed plus
//! `max_accel_mps2 × reaction_s`. A motion is the one in progress (the measured speed's
//! direction) and, where the command asks for the other direction or the vehicle stands, the
//! one the command would start (from rest: at most `max_accel_mps2 × reaction_s`). So a
//! vehicle stopped short of an obstacle may start again toward it at a speed it can still
//! stop from in the room left, and is braked again once faster.
//!
//! A point counts once the footprint, grown by the point's extent, reaches it. Where the
//! vehicle already stands within a point's extent (a coarse raster cannot say on which side
//! of the cell the obstacle is), the point counts once the motion brings the footprint
//! [`CLOSER_M`] closer to it than it is: the vehicle may move along it or away from it, not
//! toward it; a point on or inside the footprint itself always counts.

use glide_messages::local::ControlCommand;
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;

use crate::config::EmergencyBrakeConfig;
use crate::sweep::{first_contact, to_vehicle_frame, Direction, Footprint};

/// Below this speed the vehicle stands, and a command asks for no motion, m/s.
pub const STANDING_MPS: f64 = 0.05;

/// Standing within a point's extent, the vehicle may not come this much closer to it,
/// metres (see the module's documentation).
pub const CLOSER_M: f64 = 0.02;

/// One motion the envelope covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Which way.
    pub direction: Direction,
    /// The speed it is checked at, m/s (non-negative).
    pub speed_mps: f64,
    /// Its length along the arc: reaction, braking and margin, metres.
    pub reach_m: f64,
}

/// The first obstacle point the envelope meets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The point, fleet ENU.
    pub point: Point2,
    /// Travel along the arc until the footprint would touch it, metres.
    pub distance_m: f64,
    /// The motion that meets it.
    pub motion: Motion,
}

/// The envelope of one command from one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct StoppingEnvelope {
    rear: Pose2,
    curvature: f64,
    motions: Vec<Motion>,
}

impl StoppingEnvelope {
    /// The envelope of `cmd` from the body-centre pose `centre` at the measured `speed_mps`
    /// (signed), along the arc of the command's road-wheel angle (clamped to the vehicle's
    /// lock). A standing vehicle asked to stand has none.
    pub fn new(
        config: &EmergencyBrakeConfig,
        ugv: &UgvParams,
        centre: Pose2,
        speed_mps: f64,
        cmd: &ControlCommand,
    ) -> Self {
        let lock = ugv.max_road_wheel_angle_deg.to_radians();
        let curvature = cmd.road_wheel_angle_rad.clamp(-lock, lock).tan() / ugv.wheelbase_m;
        let motions = motions(config, ugv, speed_mps, cmd);
        Self { rear: ugv.rear_axle_of(centre), curvature, motions }
    }

    /// The motions it covers (none, one, or both directions).
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }

    /// The road-wheel arc's curvature, 1/m (positive to the left).
    pub fn curvature(&self) -> f64 {
        self.curvature
    }

    /// The nearest of `points` (fleet ENU), each reaching `extent_m` around it, that the
    /// footprint meets within a motion's reach (see the module's documentation); ties go to
    /// the earlier point. Non-finite points are skipped.
    pub fn first_contact(&self, footprint: &Footprint, points: &[Point2], extent_m: f64) -> Option<Contact> {
        let grown = footprint.grown(extent_m);
        let mut best: Option<Contact> = None;
        for m in &self.motions {
            for &p in points {
                let local = to_vehicle_frame(self.rear, p);
                let now = footprint.clearance(local);
                let met = if now > extent_m {
                    first_contact(&grown, self.curvature, m.direction, local, m.reach_m)
                } else if now > CLOSER_M {
                    let closer = footprint.grown(now - CLOSER_M);
                    first_contact(&closer, self.curvature, m.direction, local, m.reach_m)
                } else if now.is_finite() {
                    Some(0.0)
                } else {
                    None
                };
                let Some(d) = met else { continue };
                if best.is_none_or(|b| d < b.distance_m) {
                    best = Some(Contact { point: p, distance_m: d, motion: *m });
                }
            }
        }
        best
    }
}

/// The motions of `cmd` at the measured `speed` (see the module's documentation).
fn motions(config: &EmergencyBrakeConfig, ugv: &UgvParams, speed: f64, cmd: &ControlCommand) -> Vec<Motion> {
    let direction_of = |v: f64| if v > 0.0 { Direction::Forward } else { Direction::Reverse };
    let target = cmd.target_speed_mps.clamp(-ugv.max_reverse_speed_mps, ugv.max_speed_mps);
    let asked = (target.abs() >= STANDING_MPS).then(|| direction_of(target));
    let moving = (speed.abs() >= STANDING_MPS).then(|| direction_of(speed));
    let gain = ugv.max_accel_mps2 * config.reaction_s;
    let toward = |from: f64| target.abs().min(from + gain);
    let motion = |direction, speed_mps: f64| Motion { direction, speed_mps, reach_m: config.reach_m(speed_mps) };
    let mut out = Vec::with_capacity(2);
    if let Some(d) = moving {
        let v = speed.abs();
        out.push(motion(d, if asked == Some(d) { v.max(toward(v)) } else { v }));
    }
    if let Some(d) = asked.filter(|d| moving != Some(*d)) {
        out.push(motion(d, toward(0.0)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(v: f64, angle: f64) -> ControlCommand {
        ControlCommand { stamp_us: 0, target_speed_mps: v, road_wheel_angle_rad: angle, brake: 0.0 }
    }

    fn envelope(speed: f64, cmd: ControlCommand) -> StoppingEnvelope {
        let (c, u) = (EmergencyBrakeConfig::default(), UgvParams::default());
        StoppingEnvelope::new(&c, &u, Pose2::new(0.0, 0.0, 0.0), speed, &cmd)
    }

    #[test]
    fn a_moving_vehicle_looks_the_way_it_moves_and_the_way_it_is_asked() {
        let c = EmergencyBrakeConfig::default();
        let e = envelope(1.5, drive(2.0, 0.0));
        // Toward a faster command: 1.5 m/s plus what 1 m/s² adds in 0.3 s.
        assert_eq!(e.motions().len(), 1);
        let m = e.motions()[0];
        assert_eq!(m.direction, Direction::Forward);
        assert!((m.speed_mps - 1.8).abs() < 1e-12 && (m.reach_m - c.reach_m(1.8)).abs() < 1e-12, "{m:?}");
        // Slowing down, the measured speed counts.
        assert_eq!(envelope(1.5, drive(0.5, 0.0)).motions()[0].speed_mps, 1.5);
        // Still rolling forward and asked to reverse: both ways.
        let both = envelope(0.8, drive(-0.5, 0.0));
        let dirs: Vec<Direction> = both.motions().iter().map(|m| m.direction).collect();
        assert_eq!(dirs, [Direction::Forward, Direction::Reverse]);
        assert!((both.motions()[1].speed_mps - 0.3).abs() < 1e-12, "from rest: 0.3 s at 1 m/s²");
        // Standing and asked to stand: nothing to check.
        assert!(envelope(0.0, ControlCommand::stop(0, 0.3)).motions().is_empty());
        assert!(envelope(0.01, drive(0.02, 0.0)).motions().is_empty());
    }

    #[test]
    fn the_nearest_point_within_reach_is_the_contact() {
        let u = UgvParams::default();
        let f = Footprint::of(&u);
        // Heading east from the origin (the body centre): the front bumper is at x = 1.8.
        let e = envelope(2.0, drive(2.0, 0.0));
        let reach = e.motions()[0].reach_m;
        let points = [Point2::new(1.8 + reach + 0.1, 0.0), Point2::new(1.8 + 1.0, 0.3), Point2::new(1.8 + 0.5, 2.0)];
        let c = e.first_contact(&f, &points, 0.0).unwrap();
        assert_eq!(c.point, points[1]);
        assert!((c.distance_m - 1.0).abs() < 1e-9, "{c:?}");
        assert!(e.first_contact(&f, &[points[0], points[2]], 0.0).is_none(), "beyond the reach, beside the lane");
        // The extent grows the footprint: this point is 0.2 m off the lane's side.
        assert!(e.first_contact(&f, &[Point2::new(2.3, 0.75 + 0.2)], 0.25).is_some());
        assert!(e.first_contact(&f, &[Point2::new(f64::NAN, 0.0)], 0.25).is_none());
        // Standing within a point's extent, beside the body: driving along it or away from
        // it passes, turning toward it does not; on the body itself it always counts.
        let lock = u.max_road_wheel_angle_deg.to_radians();
        let beside = [Point2::new(0.0, -(0.75 + 0.15))];
        let from_rest = |angle| envelope(0.0, drive(1.0, angle));
        assert!(from_rest(0.0).first_contact(&f, &beside, 0.25).is_none(), "along it");
        assert!(from_rest(lock).first_contact(&f, &beside, 0.25).is_none(), "turning away");
        assert!(from_rest(-lock).first_contact(&f, &beside, 0.25).is_some(), "turning toward it");
        let touching = [Point2::new(0.0, -(0.75 + 0.01))];
        assert_eq!(from_rest(0.0).first_contact(&f, &touching, 0.25).map(|c| c.distance_m), Some(0.0));
        // Steering hard left brings the left point into the sweep.
        let left = envelope(2.0, drive(2.0, lock));
        assert!(left.curvature() > 0.2);
        assert!(left.first_contact(&f, &[Point2::new(1.8 + 1.2, 1.4)], 0.0).is_some());
        assert!(e.first_contact(&f, &[Point2::new(1.8 + 1.2, 1.4)], 0.0).is_none());
    }
}
