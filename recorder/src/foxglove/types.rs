//! The Foxglove well-known messages the views write, as serde values (JSON encoding).

use serde::Serialize;

/// A time, `{sec, nsec}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Time {
    /// Seconds.
    pub sec: u64,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl Time {
    /// The time of `ns` nanoseconds.
    pub fn from_ns(ns: u64) -> Self {
        Self { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 }
    }
}

/// A vector or point, metres.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A rotation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// A rotation by `yaw_rad` about +z (an ENU heading).
    pub fn yaw(yaw_rad: f64) -> Self {
        let (s, c) = (yaw_rad / 2.0).sin_cos();
        Self { x: 0.0, y: 0.0, z: s, w: c }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::yaw(0.0)
    }
}

/// A position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// The planar pose at (`x`, `y`) heading `yaw_rad` (ENU).
    pub fn planar(x: f64, y: f64, yaw_rad: f64) -> Self {
        Self { position: Vector3 { x, y, z: 0.0 }, orientation: Quaternion::yaw(yaw_rad) }
    }
}

/// A colour, components 0 to 1.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

/// `foxglove.LocationFix`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocationFix {
    /// When.
    pub timestamp: Time,
    /// The frame of the fix.
    pub frame_id: String,
    /// Degrees, WGS84.
    pub latitude: f64,
    /// Degrees, WGS84.
    pub longitude: f64,
    /// Metres above the ellipsoid.
    pub altitude: f64,
    /// Row-major 3 x 3, m², ENU.
    pub position_covariance: [f64; 9],
    /// 0 unknown, 1 approximated, 2 diagonal known, 3 known.
    pub position_covariance_type: u8,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseInFrame {
    /// When.
    pub timestamp: Time,
    /// The frame the pose is in.
    pub frame_id: String,
    /// The pose.
    pub pose: Pose,
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    /// When.
    pub timestamp: Time,
    /// The parent frame.
    pub parent_frame_id: String,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's origin in the parent, metres.
    pub translation: Vector3,
    /// The child's orientation in the parent.
    pub rotation: Quaternion,
}

/// One field of a grid cell.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PackedElementField {
    /// Its name.
    pub name: String,
    /// Byte offset in the cell.
    pub offset: u32,
    /// `foxglove.NumericType` (1: UINT8).
    #[serde(rename = "type")]
    pub numeric_type: u8,
}

/// `foxglove.NumericType` UINT8.
pub const UINT8: u8 = 1;

/// `foxglove.Grid`: rows along +y from `pose`'s origin, columns along +x.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    /// When.
    pub timestamp: Time,
    /// The frame.
    pub frame_id: String,
    /// The corner of cell (0, 0).
    pub pose: Pose,
    /// Columns.
    pub column_count: u32,
    /// Cell size, metres (`{x, y}`).
    pub cell_size: CellSize,
    /// Bytes per row.
    pub row_stride: u32,
    /// Bytes per cell.
    pub cell_stride: u32,
    /// The fields of a cell.
    pub fields: Vec<PackedElementField>,
    /// The cells, base64.
    pub data: String,
}

/// A grid cell's size, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CellSize {
    /// Along +x.
    pub x: f64,
    /// Along +y.
    pub y: f64,
}

/// A sphere.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpherePrimitive {
    /// Its centre.
    pub pose: Pose,
    /// Its diameters, metres.
    pub size: Vector3,
    /// Its colour.
    pub color: Color,
}

/// A polyline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    /// 0 line strip, 1 loop, 2 list.
    #[serde(rename = "type")]
    pub line_type: u8,
    /// The frame of the points.
    pub pose: Pose,
    /// Width, metres.
    pub thickness: f64,
    /// Width in pixels instead.
    pub scale_invariant: bool,
    /// The points.
    pub points: Vec<Vector3>,
    /// Its colour.
    pub color: Color,
}

/// A text label.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextPrimitive {
    /// Where.
    pub pose: Pose,
    /// Faces the camera.
    pub billboard: bool,
    /// Size.
    pub font_size: f64,
    /// Size in pixels.
    pub scale_invariant: bool,
    /// Its colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.SceneEntity`: what replaces the entity of the same id.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    /// When.
    pub timestamp: Time,
    /// The frame.
    pub frame_id: String,
    /// Its id (a later entity of the same id replaces it).
    pub id: String,
    /// How long it shows; zero: until replaced.
    pub lifetime: Time,
    /// Moves with its frame.
    pub frame_locked: bool,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Texts.
    pub texts: Vec<TextPrimitive>,
}

/// `foxglove.SceneUpdate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneUpdate {
    /// Entities removed (none here).
    pub deletions: Vec<()>,
    /// Entities added or replaced.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.Log` levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(into = "u8")]
pub enum LogLevel {
    /// Debug.
    Debug,
    /// Info.
    Info,
    /// Warning.
    Warning,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl From<LogLevel> for u8 {
    fn from(l: LogLevel) -> u8 {
        match l {
            LogLevel::Debug => 1,
            LogLevel::Info => 2,
            LogLevel::Warning => 3,
            LogLevel::Error => 4,
            LogLevel::Fatal => 5,
        }
    }
}

/// `foxglove.Log`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Log {
    /// When.
    pub timestamp: Time,
    /// Severity.
    pub level: LogLevel,
    /// The line.
    pub message: String,
    /// Who said it (a core, the supervisor).
    pub name: String,
    /// Source file (empty).
    pub file: String,
    /// Source line (0).
    pub line: u32,
}

/// `foxglove.CompressedImage`: a camera frame as JPEG or PNG.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompressedImage {
    /// The capture time.
    pub timestamp: Time,
    /// The camera's frame.
    pub frame_id: String,
    /// The encoded image, base64.
    pub data: String,
    /// `jpeg` or `png`.
    pub format: String,
}

/// A point in image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Point2 {
    /// Column, pixels from the left.
    pub x: f64,
    /// Row, pixels from the top.
    pub y: f64,
}

/// `foxglove.PointsAnnotation` of type `LINE_LOOP`: a closed outline over an image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointsAnnotation {
    /// The image's capture time (Foxglove draws it over the image of this time).
    pub timestamp: Time,
    /// 1 POINTS, 2 LINE_LOOP, 3 LINE_STRIP, 4 LINE_LIST.
    #[serde(rename = "type")]
    pub kind: u8,
    /// The outline's corners, pixels.
    pub points: Vec<Point2>,
    /// The outline's colour.
    pub outline_color: Color,
    /// Per-point colours (none).
    pub outline_colors: Vec<Color>,
    /// Fill (transparent).
    pub fill_color: Color,
    /// Line width, pixels.
    pub thickness: f64,
}

/// `foxglove.TextAnnotation`: a label over an image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextAnnotation {
    /// The image's capture time.
    pub timestamp: Time,
    /// Where, pixels (the text's bottom-left).
    pub position: Point2,
    /// The text.
    pub text: String,
    /// Font size, pixels.
    pub font_size: f64,
    /// Text colour.
    pub text_color: Color,
    /// Background colour.
    pub background_color: Color,
}

/// `foxglove.ImageAnnotations`: outlines and labels drawn over a camera image.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ImageAnnotations {
    /// Circles (none).
    pub circles: Vec<serde_json::Value>,
    /// Outlines.
    pub points: Vec<PointsAnnotation>,
    /// Labels.
    pub texts: Vec<TextAnnotation>,
}

/// `LINE_LOOP`, [`PointsAnnotation::kind`].
pub const LINE_LOOP: u8 = 2;

impl ImageAnnotations {
    /// Add a box `(x0, y0)`–`(x1, y1)` (pixels) at `timestamp`, labelled `label`.
    pub fn boxed(&mut self, timestamp: Time, (x0, y0, x1, y1): (f64, f64, f64, f64), label: String, color: Color) {
        let p = |x, y| Point2 { x, y };
        self.points.push(PointsAnnotation {
            timestamp,
            kind: LINE_LOOP,
            points: vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)],
            outline_color: color,
            outline_colors: Vec::new(),
            fill_color: Color::default(),
            thickness: 2.0,
        });
        self.texts.push(TextAnnotation {
            timestamp,
            position: p(x0, (y0 - 4.0).max(12.0)),
            text: label,
            font_size: 12.0,
            text_color: color,
            background_color: Color { r: 0.0, g: 0.0, b: 0.0, a: 0.5 },
        });
    }
}
