//! `nav_msgs/msg/Odometry`, as the decoder returns it.
//!
//! ```text
//! std_msgs/Header header            stamp {int32 sec, uint32 nanosec}, string frame_id
//! string child_frame_id
//! geometry_msgs/PoseWithCovariance pose
//!   Pose pose                       Point position {x y z}, Quaternion orientation {x y z w}
//!   float64[36] covariance          row-major, (x, y, z, rot x, rot y, rot z)
//! geometry_msgs/TwistWithCovariance twist
//!   Twist twist                     Vector3 linear, Vector3 angular (in child_frame_id)
//!   float64[36] covariance
//! ```

/// ROS time: seconds and nanoseconds since the UNIX epoch (`builtin_interfaces/Time`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stamp {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `0 ..= 999_999_999`.
    pub nanosec: u32,
}

impl Stamp {
    /// The stamp in µs since the UNIX epoch (negative before 1970).
    pub fn unix_us(&self) -> i64 {
        i64::from(self.sec) * 1_000_000 + i64::from(self.nanosec / 1000)
    }
}

/// One `nav_msgs/msg/Odometry`.
#[derive(Debug, Clone, PartialEq)]
pub struct Odometry {
    /// `header.stamp`.
    pub stamp: Stamp,
    /// `header.frame_id`: the frame of the pose (`map`, `odom`).
    pub frame_id: String,
    /// The frame of the twist (`base_link`).
    pub child_frame_id: String,
    /// `pose.pose.position`, metres.
    pub position: [f64; 3],
    /// `pose.pose.orientation`, quaternion x, y, z, w.
    pub orientation: [f64; 4],
    /// `pose.covariance`, row-major 6×6.
    pub pose_covariance: [f64; 36],
    /// `twist.twist.linear`, m/s.
    pub linear: [f64; 3],
    /// `twist.twist.angular`, rad/s.
    pub angular: [f64; 3],
    /// `twist.covariance`, row-major 6×6.
    pub twist_covariance: [f64; 36],
}

impl Default for Odometry {
    /// Zeros and empty frame ids (the orientation too: not a rotation).
    fn default() -> Self {
        Self {
            stamp: Stamp::default(),
            frame_id: String::new(),
            child_frame_id: String::new(),
            position: [0.0; 3],
            orientation: [0.0; 4],
            pose_covariance: [0.0; 36],
            linear: [0.0; 3],
            angular: [0.0; 3],
            twist_covariance: [0.0; 36],
        }
    }
}
