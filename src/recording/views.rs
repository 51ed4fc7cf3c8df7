//! The views every vehicle's recording has, under `/<role>/`: its pose and transform in the
//! fleet ENU frame, its GNSS position as a location fix (through the fleet datum), a log,
//! and its control commands to the vehicle as log lines.

use glide_messages::Pose2;
use glide_recorder::foxglove::{self as fg, WellKnown};
use glide_recorder::{ChannelId, Recorder};

use super::writer::{Output, Writer};

/// The pose and transform views' rate, per second of mission time.
const POSE_HZ: f64 = 10.0;
/// The location fix's rate.
const FIX_HZ: f64 = 2.0;

/// A rate limit in mission time.
#[derive(Debug, Default)]
pub(crate) struct Every {
    next_us: u64,
}

impl Every {
    /// Whether a message at `t_us` is due at `hz`; if so, the next is one period later.
    pub(crate) fn due(&mut self, t_us: u64, hz: f64) -> bool {
        if t_us < self.next_us {
            return false;
        }
        self.next_us = t_us + (1e6 / hz) as u64;
        true
    }
}

/// A `foxglove.Log` line on `channel`.
pub(crate) fn line<O: Output>(
    w: &mut Writer<O>,
    channel: ChannelId,
    t_us: u64,
    level: fg::LogLevel,
    name: &str,
    message: String,
) {
    let log = fg::Log { timestamp: w.stamp(t_us), level, message, name: name.to_owned(), file: String::new(), line: 0 };
    w.view(t_us, channel, &log);
}

/// The fleet datum: latitude, longitude (degrees), altitude (metres).
pub(crate) type Datum = (f64, f64, f64);

/// A vehicle's common views (see the module docs).
pub(crate) struct VehicleViews {
    pose: ChannelId,
    transform: ChannelId,
    fix: ChannelId,
    log: ChannelId,
    commands: ChannelId,
    frame: String,
    datum: Datum,
    pose_every: Every,
    fix_every: Every,
}

impl VehicleViews {
    /// Register the views of the vehicle whose topics start with `/<prefix>/` and whose body
    /// frame is `prefix`.
    pub(crate) fn register(rec: &mut Recorder, prefix: &str, datum: Datum) -> Self {
        Self {
            pose: rec.channel(WellKnown::PoseInFrame.channel(&format!("/{prefix}/pose"))),
            transform: rec.channel(WellKnown::FrameTransform.channel(&format!("/{prefix}/transform"))),
            fix: rec.channel(WellKnown::LocationFix.channel(&format!("/{prefix}/fix"))),
            log: rec.channel(WellKnown::Log.channel(&format!("/{prefix}/log"))),
            commands: rec.channel(WellKnown::Log.channel(&format!("/{prefix}/commands"))),
            frame: prefix.to_owned(),
            datum,
            pose_every: Every::default(),
            fix_every: Every::default(),
        }
    }

    /// A log line from `name` at `t_us`.
    pub(crate) fn log<O: Output>(
        &self,
        w: &mut Writer<O>,
        t_us: u64,
        level: fg::LogLevel,
        name: &str,
        message: String,
    ) {
        line(w, self.log, t_us, level, name, message);
    }

    /// A control command `name` gave the vehicle at `t_us`, as a log line.
    pub(crate) fn command<O: Output>(&self, w: &mut Writer<O>, t_us: u64, name: &str, message: String) {
        line(w, self.commands, t_us, fg::LogLevel::Info, name, message);
    }

    /// The vehicle stands at `pose`, `altitude_m` above the datum, at `t_us` (written at
    /// the views' rates).
    pub(crate) fn pose<O: Output>(&mut self, w: &mut Writer<O>, t_us: u64, pose: Pose2, altitude_m: f64) {
        let stamp = w.stamp(t_us);
        if self.pose_every.due(t_us, POSE_HZ) {
            let mut at = fg::Pose::planar(pose.x, pose.y, pose.heading_rad);
            at.position.z = altitude_m;
            w.view(t_us, self.pose, &fg::PoseInFrame { timestamp: stamp, frame_id: "enu".into(), pose: at });
            let tf = fg::FrameTransform {
                timestamp: stamp,
                parent_frame_id: "enu".into(),
                child_frame_id: self.frame.clone(),
                translation: fg::Vector3 { x: pose.x, y: pose.y, z: altitude_m },
                rotation: fg::Quaternion::yaw(pose.heading_rad),
            };
            w.view(t_us, self.transform, &tf);
        }
        if self.fix_every.due(t_us, FIX_HZ) {
            // A local tangent plane at the datum: centimetres over the few hundred metres of a
            // mission, enough for a map panel.
            const A: f64 = 6_378_137.0;
            const E2: f64 = 6.694_379_990_14e-3;
            let (lat_deg, lon_deg, alt_m) = self.datum;
            let lat = lat_deg.to_radians();
            let w_ = (1.0 - E2 * lat.sin().powi(2)).sqrt();
            let (north_r, east_r) = (A * (1.0 - E2) / w_.powi(3), A / w_ * lat.cos());
            let fix = fg::LocationFix {
                timestamp: stamp,
                frame_id: self.frame.clone(),
                latitude: lat_deg + (pose.y / north_r).to_degrees(),
                longitude: lon_deg + (pose.x / east_r).to_degrees(),
                altitude: alt_m + altitude_m,
                position_covariance: [0.0; 9],
                position_covariance_type: 0,
            };
            w.view(t_us, self.fix, &fix);
        }
    }
}
