//! Shared by the integration tests: the Python fixture and its scene.

#![allow(dead_code, unreachable_pub, missing_docs)]

use glide_lidar::encode::{Scene, SensorPose, Wall};
use glide_lidar::packet::PACKET_LEN;
use glide_messages::{Point2, Pose2};

/// The fixture's packets and its description.
pub struct Fixture {
    /// The packets, one 1206-byte payload each.
    pub packets: Vec<Vec<u8>>,
    /// The JSON description.
    pub scene: serde_json::Value,
}

/// Read the fixture written by `scripts/make-lidar-fixture`.
pub fn fixture() -> Fixture {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let bin = std::fs::read(dir.join("vlp32c-walls.bin")).expect("run scripts/make-lidar-fixture");
    let scene = serde_json::from_str(&std::fs::read_to_string(dir.join("vlp32c-walls.json")).unwrap()).unwrap();
    assert_eq!(bin.len() % PACKET_LEN, 0);
    Fixture { packets: bin.chunks(PACKET_LEN).map(<[u8]>::to_vec).collect(), scene }
}

impl Fixture {
    /// The sensor's pose in ENU.
    pub fn sensor(&self) -> SensorPose {
        let s = &self.scene["sensor"];
        let f = |k: &str| s[k].as_f64().unwrap();
        SensorPose { x: f("x"), y: f("y"), z: f("z"), yaw_rad: f("yaw_rad") }
    }

    /// The vehicle's pose: the sensor is mounted at its pose point, facing forward.
    pub fn vehicle(&self) -> Pose2 {
        let s = self.sensor();
        Pose2::new(s.x, s.y, s.yaw_rad)
    }

    /// The walls in ENU.
    pub fn walls(&self) -> Vec<(Point2, Point2)> {
        let p = |v: &serde_json::Value| Point2::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
        self.scene["walls_enu"].as_array().unwrap().iter().map(|w| (p(&w["a"]), p(&w["b"]))).collect()
    }

    /// The scene for the crate's encoder.
    pub fn rust_scene(&self) -> Scene {
        let h = self.scene["wall_height_m"].as_f64().unwrap();
        Scene {
            walls: self.walls().into_iter().map(|(a, b)| Wall { a, b, height_m: h }).collect(),
            boxes: vec![],
            ground: true,
        }
    }

    /// The first firing's sensor time, microseconds.
    pub fn start_us(&self) -> f64 {
        self.scene["start_us"].as_f64().unwrap()
    }
}

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let (ex, ey) = (b.x - a.x, b.y - a.y);
    let u = (((p.x - a.x) * ex + (p.y - a.y) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
    (p.x - a.x - u * ex).hypot(p.y - a.y - u * ey)
}

/// Whether the open segments `p`–`q` and `a`–`b` cross.
pub fn crosses(p: Point2, q: Point2, a: Point2, b: Point2) -> bool {
    let cross = |o: Point2, s: Point2, t: Point2| (s.x - o.x) * (t.y - o.y) - (s.y - o.y) * (t.x - o.x);
    let (d1, d2) = (cross(a, b, p), cross(a, b, q));
    let (d3, d4) = (cross(p, q, a), cross(p, q, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}
