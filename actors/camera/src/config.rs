//! The `[camera_source]` section of a UAV's config: what feeds the vehicle's camera service.

use std::path::{Path, PathBuf};

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::Fourcc;

/// Which source publishes the vehicle's camera frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SourceKind {
    /// Another process publishes into the camera service (a vendor SDK, a GStreamer
    /// element, `scripts/examples/publish_camera.py`); the vehicle runs no camera actor.
    #[default]
    External,
    /// The images of a folder, replayed at a fixed rate (`[camera_source.folder]`).
    Folder,
    /// A V4L2 camera (`[camera_source.v4l2]`; needs a `glide` built with `--features v4l2`).
    V4l2,
}

impl SourceKind {
    /// The config spelling.
    pub const fn as_str(self) -> &'static str {
        match self {
            SourceKind::External => "external",
            SourceKind::Folder => "folder",
            SourceKind::V4l2 => "v4l2",
        }
    }
}

/// A folder of PNG and JPEG files replayed as a camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FolderConfig {
    /// The folder, relative to the config file.
    pub path: PathBuf,
    /// Frames a second.
    pub rate_hz: f64,
    /// Start again from the first file after the last (else the replay ends there).
    #[serde(rename = "loop")]
    pub looping: bool,
}

impl Default for FolderConfig {
    fn default() -> Self {
        Self { path: PathBuf::new(), rate_hz: 10.0, looping: false }
    }
}

impl FolderConfig {
    /// Nanoseconds between frames.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz).round() as u64
    }
}

/// A V4L2 capture device and the format asked of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct V4l2Config {
    /// The device node.
    pub device: PathBuf,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The pixel format asked of the camera (converted to RGB8 on the way into the service).
    pub fourcc: Fourcc,
    /// Frames a second asked of the camera (its frame interval 1/fps).
    pub fps: u32,
}

impl Default for V4l2Config {
    fn default() -> Self {
        Self { device: PathBuf::from("/dev/video0"), width: 640, height: 480, fourcc: Fourcc::Yuyv, fps: 30 }
    }
}

/// What feeds the vehicle's camera service, and how a source that cannot be opened is
/// retried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSourceConfig {
    /// `external` | `folder` | `v4l2`.
    pub kind: SourceKind,
    /// How long after a source could not be opened (or was lost) to try again, seconds.
    pub retry_s: f64,
    /// The folder replay (used when `kind = "folder"`).
    pub folder: FolderConfig,
    /// The V4L2 camera (used when `kind = "v4l2"`).
    pub v4l2: V4l2Config,
}

impl Default for CameraSourceConfig {
    fn default() -> Self {
        Self { kind: SourceKind::External, retry_s: 5.0, folder: FolderConfig::default(), v4l2: V4l2Config::default() }
    }
}

/// Whether this build has the V4L2 source (the crate's `v4l2` feature).
pub const V4L2_BUILT: bool = cfg!(feature = "v4l2");

impl CameraSourceConfig {
    /// Whether the vehicle runs a camera actor (any kind but `external`).
    pub fn runs_a_source(&self) -> bool {
        self.kind != SourceKind::External
    }

    /// The folder made absolute against `dir` (the config file's directory).
    pub fn resolved(mut self, dir: &Path) -> Self {
        let p = &mut self.folder.path;
        if !p.as_os_str().is_empty() && p.is_relative() {
            *p = dir.join(&*p);
        }
        self
    }

    /// Bytes of the largest RGB8 frame the configured source will publish, where the config
    /// says (a V4L2 camera's size; a folder's images are checked one by one).
    pub fn fixed_frame_bytes(&self) -> Option<u64> {
        (self.kind == SourceKind::V4l2).then(|| u64::from(self.v4l2.width) * u64::from(self.v4l2.height) * 3)
    }
}

impl Validate for CameraSourceConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("retry_s", self.retry_s, 0.1, 3600.0);
        match self.kind {
            SourceKind::External => {}
            SourceKind::Folder => v.section("folder", &self.folder),
            SourceKind::V4l2 => {
                v.check(
                    "kind",
                    V4L2_BUILT,
                    "this glide was built without V4L2 support: build it with `--features v4l2`",
                );
                v.section("v4l2", &self.v4l2);
            }
        }
    }
}

impl Validate for FolderConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("path", !self.path.as_os_str().is_empty(), "a folder replay needs the folder of its images");
        v.range("rate_hz", self.rate_hz, 0.01, 1000.0);
    }
}

impl Validate for V4l2Config {
    fn validate(&self, v: &mut Validator) {
        v.check("device", !self.device.as_os_str().is_empty(), "needs the device node (/dev/video0)");
        v.range("width", f64::from(self.width), 16.0, 8192.0);
        v.range("height", f64::from(self.height), 16.0, 8192.0);
        v.check(
            "width",
            !self.fourcc.needs_even_width() || self.width.is_multiple_of(2),
            format!("{} carries colour for pairs of pixels: the width must be even", self.fourcc),
        );
        v.check(
            "height",
            !self.fourcc.needs_even_height() || self.height.is_multiple_of(2),
            format!("{} carries colour for pairs of rows: the height must be even", self.fourcc),
        );
        v.range("fps", f64::from(self.fps), 1.0, 1000.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(src: &str) -> Vec<(String, String)> {
        let c: CameraSourceConfig = toml::from_str(src).unwrap();
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn defaults_are_external_and_valid() {
        let c = CameraSourceConfig::default();
        assert!(!c.runs_a_source());
        assert!(problems("").is_empty());
        // The sections of kinds not chosen are not checked (an operator may keep both).
        assert!(problems("[folder]\nrate_hz = 0.0\n[v4l2]\nwidth = 3\n").is_empty());
    }

    #[test]
    fn a_folder_needs_its_path_and_a_rate() {
        let keys = |src| problems(src).into_iter().map(|p| p.0).collect::<Vec<_>>();
        assert_eq!(keys("kind = \"folder\"\n"), ["folder.path"]);
        assert_eq!(keys("kind = \"folder\"\n[folder]\npath = \"imgs\"\nrate_hz = 0.0\n"), ["folder.rate_hz"]);
        let c: CameraSourceConfig =
            toml::from_str("kind = \"folder\"\n[folder]\npath = \"imgs\"\nrate_hz = 4.0\nloop = true\n").unwrap();
        assert!(c.folder.looping && c.runs_a_source());
        assert_eq!(c.folder.period_ns(), 250_000_000);
        assert_eq!(c.clone().resolved(Path::new("/etc/glide")).folder.path, PathBuf::from("/etc/glide/imgs"));
        assert!(toml::from_str::<CameraSourceConfig>("[folder]\nrepeat = true\n").is_err(), "unknown keys");
        assert!(toml::from_str::<CameraSourceConfig>("kind = \"usb\"\n").is_err());
    }

    #[test]
    fn v4l2_sizes_fit_the_format() {
        let keys = |src: &str| {
            problems(&format!("kind = \"v4l2\"\n[v4l2]\n{src}"))
                .into_iter()
                .map(|p| p.0)
                .filter(|k| k != "kind")
                .collect::<Vec<_>>()
        };
        assert!(keys("").is_empty());
        assert_eq!(keys("width = 641\n"), ["v4l2.width"]);
        assert_eq!(keys("fourcc = \"nv12\"\nheight = 481\n"), ["v4l2.height"]);
        assert!(keys("fourcc = \"mjpeg\"\nwidth = 641\nheight = 481\n").is_empty(), "JPEG takes odd sizes");
        assert_eq!(keys("fps = 0\ndevice = \"\"\n"), ["v4l2.device", "v4l2.fps"]);
        let c: CameraSourceConfig = toml::from_str("kind = \"v4l2\"\n[v4l2]\nwidth = 1280\nheight = 720\n").unwrap();
        assert_eq!(c.fixed_frame_bytes(), Some(1280 * 720 * 3));
    }

    #[test]
    fn v4l2_needs_the_feature() {
        let p = problems("kind = \"v4l2\"\n");
        if V4L2_BUILT {
            assert!(p.is_empty(), "{p:?}");
        } else {
            assert_eq!(p.len(), 1);
            assert_eq!(p[0].0, "kind");
            assert!(p[0].1.contains("--features v4l2"), "{}", p[0].1);
        }
    }
}
