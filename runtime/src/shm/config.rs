//! Names and sizes of the on-host shared-memory services.

use serde::{Deserialize, Serialize};

use crate::config::{Validate, Validator};

/// iceoryx2 limits a service name to this many bytes.
const MAX_SERVICE_NAME_LEN: usize = 255;

/// How one header-plus-bytes service (camera frames, grid windows) is named and sized.
///
/// The publisher's data segment holds
/// `max_subscribers × (subscriber_buffer + subscriber_max_borrowed) + history + max_loans`
/// samples of `max_payload_bytes` each (see [`SliceServiceConfig::segment_bytes`]); iceoryx2's
/// defaults (8 subscribers, buffers of 2, 2 borrowed, 2 loans) map about 200 MB for one
/// 6 MB camera, so every number here is chosen, not inherited.
///
/// A section in a config file gives every field: the camera and grid defaults differ, so a
/// partial section would silently inherit the wrong one's numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SliceServiceConfig {
    /// Service name below the instance prefix (`camera/frames`).
    pub name: String,
    /// The largest payload one sample may carry, bytes.
    pub max_payload_bytes: usize,
    /// Samples a subscriber queues before the oldest is overwritten (safe overflow: a slow
    /// subscriber sees the newest frames, the publisher never blocks).
    pub subscriber_buffer: usize,
    /// Samples a subscriber may hold at once.
    pub subscriber_max_borrowed: usize,
    /// Samples a late subscriber receives on connection.
    pub history: usize,
    /// Samples a publisher may hold loaned (being written) at once.
    pub max_loans: usize,
    /// Subscribers the service admits.
    pub max_subscribers: usize,
    /// Publishers the service admits.
    pub max_publishers: usize,
    /// Processes (iceoryx2 nodes) that may open the service.
    pub max_nodes: usize,
}

impl SliceServiceConfig {
    /// The camera-frame service: 1920×1080 RGB (6 220 800 bytes), one detector and one spare
    /// subscriber, each queueing 2 frames and holding 1 while inferring: 7 frames, 43.5 MB.
    pub fn camera_frames() -> Self {
        Self {
            name: "camera/frames".into(),
            max_payload_bytes: 1920 * 1080 * 3,
            subscriber_buffer: 2,
            subscriber_max_borrowed: 1,
            history: 0,
            max_loans: 1,
            max_subscribers: 2,
            max_publishers: 1,
            max_nodes: 4,
        }
    }

    /// The occupancy-grid service: a 300×300 window (90 000 cells), planning plus a viewer,
    /// the latest window kept as history so a late subscriber starts from a full map.
    pub fn planning_grid() -> Self {
        Self {
            name: "mapping/grid".into(),
            max_payload_bytes: 300 * 300,
            subscriber_buffer: 4,
            subscriber_max_borrowed: 2,
            history: 1,
            max_loans: 2,
            max_subscribers: 4,
            max_publishers: 1,
            max_nodes: 6,
        }
    }

    /// The LiDAR point-cloud service: one VLP-32C revolution of dual returns (about 120 000
    /// points of 16 bytes), two subscribers each queueing 2 and holding 1: 7 clouds, 13.4 MB.
    pub fn lidar_cloud() -> Self {
        Self {
            name: "lidar/points".into(),
            max_payload_bytes: 120_000 * 16,
            subscriber_buffer: 2,
            subscriber_max_borrowed: 1,
            history: 0,
            max_loans: 1,
            max_subscribers: 2,
            max_publishers: 1,
            max_nodes: 4,
        }
    }

    /// Samples in one publisher's data segment.
    pub fn samples_per_publisher(&self) -> usize {
        self.max_subscribers * (self.subscriber_buffer + self.subscriber_max_borrowed) + self.history + self.max_loans
    }

    /// Bytes of payload one publisher maps in /dev/shm (headers and bookkeeping excluded).
    pub fn segment_bytes(&self) -> usize {
        self.samples_per_publisher() * self.max_payload_bytes
    }
}

impl Validate for SliceServiceConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("name", valid_name_part(&self.name), "must be non-empty `/`-separated words without spaces");
        v.check("max_payload_bytes", self.max_payload_bytes > 0, "must be at least 1");
        v.check("subscriber_buffer", self.subscriber_buffer > 0, "must be at least 1");
        v.check("subscriber_max_borrowed", self.subscriber_max_borrowed > 0, "must be at least 1");
        v.check("max_loans", self.max_loans > 0, "must be at least 1");
        v.check("max_subscribers", self.max_subscribers > 0, "must be at least 1");
        v.check("max_publishers", self.max_publishers > 0, "must be at least 1");
        v.check("max_nodes", self.max_nodes >= 2, "must be at least 2 (a publisher and a subscriber)");
        v.check("history", self.history <= self.subscriber_buffer, "must not exceed subscriber_buffer");
        // 4 GiB of one publisher's segment is certainly a typo (and would not fit a Jetson).
        v.check(
            "max_payload_bytes",
            self.segment_bytes() <= 4 << 30,
            format!("the publisher segment would need {} bytes (> 4 GiB)", self.segment_bytes()),
        );
    }
}

/// The shared-memory transport of one vehicle: the instance prefix and each service.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShmConfig {
    /// Prefix of every service name, `glide/<fleet>/<vehicle>`; tests use a unique one so
    /// that parallel runs never meet.
    pub prefix: String,
    /// Camera frames (`ImageHeader` + pixel bytes).
    pub camera: SliceServiceConfig,
    /// Occupancy-grid windows (`GridHeader` + cells).
    pub grid: SliceServiceConfig,
    /// LiDAR point clouds (`CloudHeader` + points).
    pub cloud: SliceServiceConfig,
    /// The longest a subscriber waits for a sample before reporting a timeout, milliseconds.
    pub receive_timeout_ms: u64,
    /// How long start-up waits for another process that is already cleaning a dead node's
    /// resources, milliseconds.
    pub cleanup_timeout_ms: u64,
}

impl ShmConfig {
    /// The prefix for `vehicle` of `fleet`: `glide/<fleet>/<vehicle>`.
    pub fn prefix_for(fleet: &str, vehicle: &str) -> String {
        format!("glide/{fleet}/{vehicle}")
    }

    /// The full iceoryx2 service name of `service`.
    pub fn service_name(&self, service: &SliceServiceConfig) -> String {
        format!("{}/{}", self.prefix, service.name)
    }
}

impl Default for ShmConfig {
    fn default() -> Self {
        Self {
            prefix: Self::prefix_for("glide", "ugv"),
            camera: SliceServiceConfig::camera_frames(),
            grid: SliceServiceConfig::planning_grid(),
            cloud: SliceServiceConfig::lidar_cloud(),
            receive_timeout_ms: 1000,
            cleanup_timeout_ms: 500,
        }
    }
}

impl Validate for ShmConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("prefix", valid_name_part(&self.prefix), "must be non-empty `/`-separated words without spaces");
        v.section("camera", &self.camera);
        v.section("grid", &self.grid);
        v.section("cloud", &self.cloud);
        v.check("grid.name", self.grid.name != self.camera.name, "must differ from camera.name");
        v.check(
            "cloud.name",
            self.cloud.name != self.camera.name && self.cloud.name != self.grid.name,
            "must differ from camera.name and grid.name",
        );
        let longest = [&self.camera, &self.grid, &self.cloud].map(|s| self.service_name(s).len()).into_iter().max();
        v.check(
            "prefix",
            longest.unwrap_or(0) <= MAX_SERVICE_NAME_LEN,
            format!("service names must fit {MAX_SERVICE_NAME_LEN} bytes"),
        );
        v.check("receive_timeout_ms", self.receive_timeout_ms > 0, "must be at least 1");
    }
}

/// Words of `[A-Za-z0-9_.-]` joined by single `/`.
fn valid_name_part(s: &str) -> bool {
    !s.is_empty()
        && s.split('/')
            .all(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &ShmConfig) -> Vec<String> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems().into_iter().map(|(k, _)| k).collect()
    }

    #[test]
    fn defaults_are_valid_and_small() {
        let c = ShmConfig::default();
        assert!(problems(&c).is_empty(), "{:?}", problems(&c));
        assert_eq!(c.service_name(&c.camera), "glide/glide/ugv/camera/frames");
        assert_eq!(c.camera.samples_per_publisher(), 7);
        // Far below the ~200 MB iceoryx2's defaults would map for a 6 MB frame.
        assert!(c.camera.segment_bytes() < 50_000_000);
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = ShmConfig { prefix: "glide//x".into(), ..ShmConfig::default() };
        c.camera.subscriber_buffer = 0;
        c.grid.name = c.camera.name.clone();
        c.cloud.name = c.grid.name.clone();
        let p = problems(&c);
        assert!(p.contains(&"prefix".to_string()));
        assert!(p.contains(&"camera.subscriber_buffer".to_string()));
        assert!(p.contains(&"grid.name".to_string()));
        assert!(p.contains(&"cloud.name".to_string()));
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = toml::from_str::<ShmConfig>("prefix = \"glide/a/b\"\nbogus = 1\n").unwrap_err();
        assert!(err.to_string().contains("bogus"));
        let partial = toml::from_str::<ShmConfig>("[grid]\nmax_loans = 2\n").unwrap_err();
        assert!(partial.to_string().contains("missing field"), "{partial}");
        let ok: ShmConfig = toml::from_str("receive_timeout_ms = 50\n").unwrap();
        assert_eq!(ok.receive_timeout_ms, 50);
        assert_eq!(ok.grid, SliceServiceConfig::planning_grid());
    }
}
