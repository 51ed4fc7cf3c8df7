//! The terrain scout's airframe: a point-mass multirotor flying toward its position
//! setpoint within PX4-like limits (5 m/s horizontal, 1 m/s climb, 30° tilt). Tilt follows
//! horizontal acceleration (a hovering multirotor accelerates by tilting: tan θ = a / g), so
//! the camera's attitude gate sees the scout lean while it speeds up or brakes.

use nalgebra::{Unit, UnitQuaternion, Vector3};

/// Standard gravity, m/s².
pub const G_MPS2: f64 = 9.806_65;

/// The scout's flight limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoutLimits {
    /// Horizontal speed limit, m/s.
    pub max_speed_mps: f64,
    /// Climb and descent limit, m/s.
    pub max_climb_mps: f64,
    /// Tilt limit, degrees.
    pub max_tilt_deg: f64,
    /// Position-loop gain, 1/s (PX4's MPC_XY_P default is 0.95).
    pub position_gain: f64,
}

impl Default for ScoutLimits {
    fn default() -> Self {
        Self { max_speed_mps: 5.0, max_climb_mps: 1.0, max_tilt_deg: 30.0, position_gain: 0.95 }
    }
}

/// The scout's state, ENU metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoutModel {
    /// Limits.
    pub limits: ScoutLimits,
    /// Position `[east, north, up]`.
    pub position: [f64; 3],
    /// Velocity `[east, north, up]`.
    pub velocity: [f64; 3],
    /// Current horizontal acceleration `[east, north]`, m/s².
    pub accel: [f64; 2],
    /// Current tilt from level, radians.
    pub tilt_rad: f64,
    /// Horizontal distance flown, metres.
    pub odometer_m: f64,
}

impl ScoutModel {
    /// Hovering at `position`.
    pub fn new(limits: ScoutLimits, position: [f64; 3]) -> Self {
        Self { limits, position, velocity: [0.0; 3], accel: [0.0; 2], tilt_rad: 0.0, odometer_m: 0.0 }
    }

    /// Fly `dt` seconds toward `setpoint` (ENU).
    pub fn step(&mut self, dt: f64, setpoint: [f64; 3]) {
        let l = self.limits;
        let k = l.position_gain;
        let (ex, ey) = (setpoint[0] - self.position[0], setpoint[1] - self.position[1]);
        // Desired velocity: P on position, capped; also capped so the scout can stop in
        // the remaining distance with its acceleration limit.
        let a_max = G_MPS2 * l.max_tilt_deg.to_radians().tan();
        let dist = ex.hypot(ey);
        let v_stop = (2.0 * a_max * 0.5 * dist).sqrt();
        let v_des = (k * dist).min(l.max_speed_mps).min(v_stop);
        let (vx_d, vy_d) = if dist > 1e-9 { (ex / dist * v_des, ey / dist * v_des) } else { (0.0, 0.0) };
        let (dvx, dvy) = (vx_d - self.velocity[0], vy_d - self.velocity[1]);
        // Velocity loop with a time constant of 0.5 s, acceleration limited by tilt.
        let (mut ax, mut ay) = (dvx / 0.5, dvy / 0.5);
        let a = ax.hypot(ay);
        if a > a_max {
            ax *= a_max / a;
            ay *= a_max / a;
        }
        self.accel = [ax, ay];
        self.tilt_rad = (ax.hypot(ay) / G_MPS2).atan();
        self.velocity[0] += ax * dt;
        self.velocity[1] += ay * dt;
        let vz = (k * (setpoint[2] - self.position[2])).clamp(-l.max_climb_mps, l.max_climb_mps);
        self.velocity[2] = vz;
        let (ox, oy) = (self.position[0], self.position[1]);
        for (p, v) in self.position.iter_mut().zip(self.velocity) {
            *p += v * dt;
        }
        self.odometer_m += (self.position[0] - ox).hypot(self.position[1] - oy);
    }

    /// The airframe's attitude, body FLU → ENU. A multirotor accelerates by tilting its
    /// thrust toward the acceleration: body up is rotated toward it, about the horizontal
    /// axis perpendicular to it, by the tilt. The model has no yaw: the nose faces east.
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        let [ax, ay] = self.accel;
        match Unit::try_new(Vector3::new(-ay, ax, 0.0), 1e-9) {
            Some(axis) => UnitQuaternion::from_axis_angle(&axis, self.tilt_rad),
            None => UnitQuaternion::identity(),
        }
    }

    /// Horizontal speed, m/s.
    pub fn ground_speed_mps(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flies_to_its_setpoint_within_limits() {
        let mut s = ScoutModel::new(ScoutLimits::default(), [0.0, 0.0, 0.0]);
        let mut max_v: f64 = 0.0;
        let mut max_tilt: f64 = 0.0;
        let mut max_climb: f64 = 0.0;
        for _ in 0..(60.0 / 0.02) as usize {
            s.step(0.02, [100.0, 50.0, 15.0]);
            max_v = max_v.max(s.ground_speed_mps());
            max_tilt = max_tilt.max(s.tilt_rad);
            max_climb = max_climb.max(s.velocity[2].abs());
        }
        assert!((s.position[0] - 100.0).abs() < 0.5 && (s.position[1] - 50.0).abs() < 0.5, "{:?}", s.position);
        assert!((s.position[2] - 15.0).abs() < 0.1);
        assert!(max_v <= 5.0 + 0.1, "{max_v}");
        assert!(max_tilt <= 30f64.to_radians() + 1e-9 && max_tilt > 10f64.to_radians(), "tilts while accelerating");
        assert!(max_climb <= 1.0 + 1e-9);
    }

    #[test]
    fn it_leans_into_its_acceleration() {
        let mut s = ScoutModel::new(ScoutLimits::default(), [0.0, 0.0, 15.0]);
        s.step(0.02, [0.0, 100.0, 15.0]);
        let up = s.attitude() * Vector3::z();
        assert!(up.y > 0.3 && up.x.abs() < 1e-9, "accelerating north tilts body up toward north: {up:?}");
        assert!((up.z.acos() - s.tilt_rad).abs() < 1e-9);
    }
}
