//! The camera's intrinsics and lens distortion: from the `[camera]` config section or a ROS
//! `camera_info` YAML file, and the pixel → normalised ray step of georeferencing.
//!
//! # Conventions
//!
//! - **Pixels** are the OpenCV / ROS continuous coordinates `(u, v)`: `u` grows to the right,
//!   `v` downwards, and the *centre* of the top-left pixel is `(0, 0)` (so the image spans
//!   `-0.5 ..= width - 0.5` across). This is what `camera_info`'s `cx`, `cy` and OpenCV's
//!   `undistortPoints` refer to; the centre of a 1920 × 1080 image is `(959.5, 539.5)`.
//! - **Normalised coordinates** `(x, y)` are those of the ray `(x, y, 1)` in the camera's
//!   optical frame: `x` right, `y` down, `z` out of the lens, undistorted.
//! - **Distortion** is OpenCV's / ROS's `plumb_bob` (radial-tangential) model, applied to the
//!   normalised coordinates before the pinhole matrix. GLIDE reads the camera matrix `K` and
//!   the coefficients `D` of a `camera_info` file, the calibration of the *raw* image, as the
//!   detector sees it; the rectification and projection matrices (`R`, `P`, for rectified and
//!   stereo images) are checked for shape and otherwise not used.

use std::path::{Path, PathBuf};

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};
use yaml_rust2::{Yaml, YamlLoader};

/// [`CameraModel::undistort`] stops when an iteration moves the point by less than this, in
/// normalised coordinates (≈ 1e-9 px for any real focal length).
const UNDISTORT_TOLERANCE: f64 = 1e-12;

/// [`CameraModel::undistort`] gives up after this many iterations.
const UNDISTORT_MAX_ITERATIONS: usize = 50;

/// A converged undistortion must reproject onto the input pixel within this, pixels (a guard:
/// a converged fixed point reprojects within ~1e-9 px).
const UNDISTORT_REPROJECTION_PX: f64 = 1e-6;

/// Pinhole intrinsics, pixels.
///
/// `(cx, cy)` is the principal point in the OpenCV convention of this module: the centre of
/// the top-left pixel is `(0, 0)`. There is no skew term: GLIDE takes zero-skew cameras only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along `u`, pixels.
    pub fx: f64,
    /// Focal length along `v`, pixels.
    pub fy: f64,
    /// Principal point, `u`, pixels.
    pub cx: f64,
    /// Principal point, `v`, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// Whether the pixel coordinate `(u, v)` falls on the image: `-0.5 <= u < width - 0.5` and
    /// the same for `v` (pixel centres are at integers, the top-left one at `(0, 0)`).
    pub fn contains(&self, u: f64, v: f64) -> bool {
        (-0.5..f64::from(self.width) - 0.5).contains(&u) && (-0.5..f64::from(self.height) - 0.5).contains(&v)
    }

    /// Check the ranges: width and height > 0, `fx`, `fy` > 0 and finite, `cx` in
    /// `0 ..= width`, `cy` in `0 ..= height`.
    pub fn check(&self) -> Result<(), CalibrationError> {
        let bad = |name: &'static str, value: f64, expected: String| {
            Err(CalibrationError::OutOfRange { name, value, expected })
        };
        if self.width == 0 {
            return bad("image width", 0.0, "at least 1 pixel".into());
        }
        if self.height == 0 {
            return bad("image height", 0.0, "at least 1 pixel".into());
        }
        for (name, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return bad(name, value, "a positive focal length in pixels".into());
            }
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        if !(self.cx.is_finite() && (0.0..=w).contains(&self.cx)) {
            return bad("cx", self.cx, format!("0 ..= {w} (the image width)"));
        }
        if !(self.cy.is_finite() && (0.0..=h).contains(&self.cy)) {
            return bad("cy", self.cy, format!("0 ..= {h} (the image height)"));
        }
        Ok(())
    }
}

/// Lens distortion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Distortion {
    /// An ideal pinhole (or an image already rectified).
    None,
    /// OpenCV / ROS `plumb_bob` (= radial-tangential, Brown–Conrady): with `r² = x² + y²`,
    /// `x' = x (1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2 x²)` and
    /// `y' = y (1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2 y²) + 2 p2 x y`.
    PlumbBob {
        /// Radial, r².
        k1: f64,
        /// Radial, r⁴.
        k2: f64,
        /// Tangential (decentering), first.
        p1: f64,
        /// Tangential (decentering), second.
        p2: f64,
        /// Radial, r⁶.
        k3: f64,
    },
}

impl Distortion {
    /// `plumb_bob` from its coefficients in the OpenCV / ROS order `k1 k2 p1 p2 [k3]`: none (or
    /// all zero) is [`Distortion::None`], 4 leave `k3 = 0`, 5 give all; any other count, or a
    /// coefficient that is not finite, is an error.
    pub fn plumb_bob(coefficients: &[f64]) -> Result<Self, CalibrationError> {
        if let Some(&value) = coefficients.iter().find(|c| !c.is_finite()) {
            return Err(CalibrationError::NotFinite { key: "distortion coefficients".into(), value });
        }
        if coefficients.iter().all(|&c| c == 0.0) {
            return Ok(Distortion::None);
        }
        match *coefficients {
            [k1, k2, p1, p2] => Ok(Distortion::PlumbBob { k1, k2, p1, p2, k3: 0.0 }),
            [k1, k2, p1, p2, k3] => Ok(Distortion::PlumbBob { k1, k2, p1, p2, k3 }),
            _ => Err(CalibrationError::DistortionLength { len: coefficients.len() }),
        }
    }

    /// Normalised undistorted `(x, y)` → normalised distorted `(x', y')`.
    fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        match *self {
            Distortion::None => (x, y),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                (
                    x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
                    y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
                )
            }
        }
    }

    /// The determinant of the Jacobian of [`Self::apply`] at `(x, y)`: positive where the model
    /// is locally one-to-one and keeps the image's orientation.
    fn jacobian_det(&self, x: f64, y: f64) -> f64 {
        match *self {
            Distortion::None => 1.0,
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                // d(radial)/d(r²), times 2: d(radial)/dx = dr * x.
                let dr = 2.0 * k1 + r2 * (4.0 * k2 + 6.0 * k3 * r2);
                let a = radial + dr * x * x + 2.0 * p1 * y + 6.0 * p2 * x;
                let b = dr * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
                let d = radial + dr * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
                a * d - b * b
            }
        }
    }
}

/// A calibrated camera: pinhole intrinsics and lens distortion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// The pinhole matrix.
    pub intrinsics: Intrinsics,
    /// The lens distortion.
    pub distortion: Distortion,
}

impl CameraModel {
    /// A model from its parts, with the ranges checked ([`Intrinsics::check`]; distortion
    /// coefficients finite). Building the struct directly skips the checks.
    pub fn new(intrinsics: Intrinsics, distortion: Distortion) -> Result<Self, CalibrationError> {
        intrinsics.check()?;
        if let Distortion::PlumbBob { k1, k2, p1, p2, k3 } = distortion {
            if let Some(value) = [k1, k2, p1, p2, k3].into_iter().find(|c| !c.is_finite()) {
                return Err(CalibrationError::NotFinite { key: "distortion coefficients".into(), value });
            }
        }
        Ok(Self { intrinsics, distortion })
    }

    /// Pixel `(u, v)` → normalised undistorted image coordinates `(x, y)` of the ray
    /// `(x, y, 1)` in the camera's optical frame (x right, y down, z out of the lens).
    ///
    /// `(u, v)` are continuous pixel coordinates in the OpenCV / ROS convention: the centre of
    /// the top-left pixel is `(0, 0)`, the frame `camera_info`'s `cx`, `cy` are given in. The
    /// distortion is inverted as OpenCV's `undistortPoints` does, by the fixed-point iteration
    /// `x ← (x_d − Δx(x)) / radial(x)`, run until a step moves the point by less than 1e-12
    /// (normalised) or 50 steps; OpenCV's own default stops after 5 steps, short of converged
    /// in the corners of a wide lens, so `undistortPointsIter` with a tight criterion is the
    /// reference this matches.
    ///
    /// `None` when the input is not finite, the iteration does not converge, the radial factor
    /// turns non-positive on the way (OpenCV's "undistortion is not possible" test), or the
    /// solution lies where the distortion polynomial folds over (outside the part of the
    /// model a real lens images through).
    pub fn undistort(&self, u: f64, v: f64) -> Option<(f64, f64)> {
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let k = &self.intrinsics;
        let (x0, y0) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
        let Distortion::PlumbBob { k1, k2, p1, p2, k3 } = self.distortion else {
            return Some((x0, y0));
        };
        let (mut x, mut y) = (x0, y0);
        let mut converged = false;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            if !(radial.is_finite() && radial > 0.0) {
                return None;
            }
            let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            let (nx, ny) = ((x0 - dx) / radial, (y0 - dy) / radial);
            if !(nx.is_finite() && ny.is_finite()) {
                return None;
            }
            let step = (nx - x).abs().max((ny - y).abs());
            (x, y) = (nx, ny);
            if step < UNDISTORT_TOLERANCE {
                converged = true;
                break;
            }
        }
        let det = self.distortion.jacobian_det(x, y);
        if !(converged && det.is_finite() && det > 0.0) {
            return None;
        }
        let (ru, rv) = self.distort(x, y);
        ((ru - u).abs().max((rv - v).abs()) <= UNDISTORT_REPROJECTION_PX).then_some((x, y))
    }

    /// The inverse of [`Self::undistort`]: normalised undistorted `(x, y)` → distorted pixel
    /// `(u, v)` (the forward model, OpenCV's `projectPoints` for the point `(x, y, 1)`; for
    /// tests and the renderer's checks).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let (xd, yd) = self.distortion.apply(x, y);
        let k = &self.intrinsics;
        (k.fx * xd + k.cx, k.fy * yd + k.cy)
    }

    /// Parse the text of a ROS `camera_info` YAML file, as `camera_calibration` and
    /// `camera_calibration_parsers` write it:
    ///
    /// ```yaml
    /// image_width: 1280
    /// image_height: 720
    /// camera_name: front
    /// camera_matrix: {rows: 3, cols: 3, data: [912.35, 0, 641.27, 0, 911.8, 362.64, 0, 0, 1]}
    /// distortion_model: plumb_bob
    /// distortion_coefficients: {rows: 1, cols: 5, data: [-0.28, 0.07, 0.0003, -0.0002, 0]}
    /// rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}
    /// projection_matrix: {rows: 3, cols: 4, data: [912.35, 0, 641.27, 0, 0, 911.8, 362.64, 0, 0, 0, 1, 0]}
    /// ```
    ///
    /// Required: `image_width`, `image_height`, `camera_matrix`, `distortion_coefficients`.
    /// `distortion_model` defaults to `plumb_bob` when absent (as the ROS parsers do);
    /// `camera_name` and unknown keys are ignored; `rectification_matrix` and
    /// `projection_matrix` may be left out, and are checked to be 3 × 3 and 3 × 4 when present.
    ///
    /// Accepted distortion: `plumb_bob` with 4 (`k3 = 0`) or 5 coefficients, and any model
    /// whose coefficients are empty or all zero (no distortion). Any other model is an error
    /// naming it. The camera matrix must read `[fx 0 cx; 0 fy cy; 0 0 1]` (a non-zero skew is
    /// an error of its own); every `rows` × `cols` must match its `data`; the intrinsics must
    /// pass [`Intrinsics::check`].
    pub fn from_camera_info_yaml(text: &str) -> Result<Self, CalibrationError> {
        if text.trim_start().starts_with("%YAML:1.0") {
            return Err(CalibrationError::OpenCvFileStorage);
        }
        let docs = YamlLoader::load_from_str(text).map_err(|e| CalibrationError::Yaml(e.to_string()))?;
        let doc = match docs.first() {
            Some(Yaml::Hash(_)) => &docs[0],
            Some(other) => return Err(CalibrationError::NotAMapping { found: describe(other) }),
            None => return Err(CalibrationError::NotAMapping { found: "an empty document".into() }),
        };
        let width = dimension(doc, "image_width")?;
        let height = dimension(doc, "image_height")?;

        let k = matrix(doc, "camera_matrix", Some((3, 3)))?;
        if k[1] != 0.0 {
            return Err(CalibrationError::Skew { skew: k[1] });
        }
        if k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0 {
            let mut found = [0.0; 9];
            found.copy_from_slice(&k);
            return Err(CalibrationError::CameraMatrixLayout { found });
        }
        let intrinsics = Intrinsics { width, height, fx: k[0], fy: k[4], cx: k[2], cy: k[5] };

        let model = match get(doc, "distortion_model") {
            None => "plumb_bob".to_owned(),
            Some(Yaml::String(s)) => s.clone(),
            Some(other) => {
                return Err(CalibrationError::WrongType {
                    key: "distortion_model".into(),
                    expected: "a model name such as plumb_bob",
                    found: describe(other),
                })
            }
        };
        let d = matrix(doc, "distortion_coefficients", None)?;
        let distortion = if d.iter().all(|&c| c == 0.0) {
            Distortion::None
        } else if model == "plumb_bob" {
            Distortion::plumb_bob(&d)?
        } else {
            return Err(CalibrationError::UnsupportedDistortion { model });
        };

        if get(doc, "rectification_matrix").is_some() {
            matrix(doc, "rectification_matrix", Some((3, 3)))?;
        }
        if get(doc, "projection_matrix").is_some() {
            matrix(doc, "projection_matrix", Some((3, 4)))?;
        }
        Self::new(intrinsics, distortion)
    }

    /// Read and parse a `camera_info` YAML file ([`Self::from_camera_info_yaml`]); every error
    /// names the path.
    pub fn load_camera_info(path: &Path) -> Result<Self, CalibrationError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| CalibrationError::Read { path: path.to_owned(), source })?;
        Self::from_camera_info_yaml(&text)
            .map_err(|e| CalibrationError::InFile { path: path.to_owned(), source: Box::new(e) })
    }
}

/// Why a calibration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The camera_info file cannot be read.
    #[error("cannot read the camera_info file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A problem inside a camera_info file (wraps the others with the file's path).
    #[error("camera_info file {}: {source}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// The problem.
        source: Box<CalibrationError>,
    },
    /// Not YAML at all.
    #[error("not valid YAML: {0}")]
    Yaml(String),
    /// An OpenCV `FileStorage` file (`%YAML:1.0`, `!!opencv-matrix`), not a ROS camera_info.
    #[error(
        "this is an OpenCV FileStorage calibration (%YAML:1.0), not a ROS camera_info file: \
         write the calibration as camera_info YAML (camera_calibration's format)"
    )]
    OpenCvFileStorage,
    /// The document is not a mapping of keys.
    #[error("expected a mapping of camera_info keys (image_width, camera_matrix, ...), found {found}")]
    NotAMapping {
        /// What the document is.
        found: String,
    },
    /// A required key is absent.
    #[error("the key `{key}` is missing")]
    MissingKey {
        /// Its path, `camera_matrix.data` for a nested one.
        key: String,
    },
    /// A key holds the wrong kind of value.
    #[error("`{key}` must be {expected}, found {found}")]
    WrongType {
        /// Its path.
        key: String,
        /// What it should hold.
        expected: &'static str,
        /// What it holds.
        found: String,
    },
    /// A number that is NaN or infinite.
    #[error("`{key}` holds {value}: every value must be a finite number")]
    NotFinite {
        /// Where.
        key: String,
        /// The value.
        value: f64,
    },
    /// A matrix whose `data` does not hold `rows` × `cols` values.
    #[error("`{key}` declares {rows} x {cols} but its data holds {len} values")]
    MatrixSize {
        /// The matrix's key.
        key: String,
        /// Declared rows.
        rows: u64,
        /// Declared columns.
        cols: u64,
        /// Values in `data`.
        len: usize,
    },
    /// A matrix of the wrong shape.
    #[error("`{key}` must be {expected_rows} x {expected_cols}, found {rows} x {cols}")]
    MatrixShape {
        /// The matrix's key.
        key: String,
        /// Declared rows.
        rows: u64,
        /// Declared columns.
        cols: u64,
        /// Rows it must have.
        expected_rows: u64,
        /// Columns it must have.
        expected_cols: u64,
    },
    /// The camera matrix has a skew term.
    #[error(
        "camera_matrix has a skew of {skew} (its second value): only zero-skew cameras are \
         supported; recalibrate with zero skew (the ROS and OpenCV default)"
    )]
    Skew {
        /// `camera_matrix[0][1]`.
        skew: f64,
    },
    /// The camera matrix is not of the form `[fx 0 cx; 0 fy cy; 0 0 1]`.
    #[error("camera_matrix must read [fx, 0, cx, 0, fy, cy, 0, 0, 1], found {found:?}")]
    CameraMatrixLayout {
        /// Its nine values, row by row.
        found: [f64; 9],
    },
    /// A distortion model other than plumb_bob with non-zero coefficients.
    #[error(
        "distortion model `{model}` is not supported: only `plumb_bob` (radial-tangential, k1 k2 \
         p1 p2 k3) is; calibrate with the plumb_bob model (camera_calibration's default) or \
         rectify the images before detection and give zero distortion"
    )]
    UnsupportedDistortion {
        /// The model named.
        model: String,
    },
    /// plumb_bob with a coefficient count other than 4 or 5.
    #[error("plumb_bob distortion takes 4 or 5 coefficients (k1 k2 p1 p2 [k3]), found {len}")]
    DistortionLength {
        /// The count given.
        len: usize,
    },
    /// An intrinsic value out of its range.
    #[error("{name} = {value} is out of range: expected {expected}")]
    OutOfRange {
        /// Which value.
        name: &'static str,
        /// The value.
        value: f64,
        /// The range.
        expected: String,
    },
}

/// The value at `key` of a mapping, if present (a `null` counts as absent).
fn get<'a>(map: &'a Yaml, key: &str) -> Option<&'a Yaml> {
    match map {
        Yaml::Hash(h) => h.get(&Yaml::String(key.to_owned())).filter(|v| !matches!(v, Yaml::Null)),
        _ => None,
    }
}

fn require<'a>(map: &'a Yaml, key: &str, path: &str) -> Result<&'a Yaml, CalibrationError> {
    get(map, key).ok_or_else(|| CalibrationError::MissingKey { key: path.to_owned() })
}

/// A short description of a YAML value for error messages.
fn describe(value: &Yaml) -> String {
    match value {
        Yaml::Real(s) => format!("the number {s}"),
        Yaml::Integer(i) => format!("the integer {i}"),
        Yaml::String(s) => format!("the text {s:?}"),
        Yaml::Boolean(b) => format!("{b}"),
        Yaml::Array(a) => format!("a list of {} values", a.len()),
        Yaml::Hash(_) => "a mapping".into(),
        Yaml::Alias(_) => "an alias".into(),
        Yaml::Null => "nothing".into(),
        Yaml::BadValue => "an unreadable value".into(),
    }
}

/// A positive integer: an image dimension.
fn dimension(doc: &Yaml, key: &str) -> Result<u32, CalibrationError> {
    match require(doc, key, key)? {
        Yaml::Integer(i) if *i > 0 && *i <= i64::from(u32::MAX) => Ok(*i as u32),
        other => Err(CalibrationError::WrongType {
            key: key.into(),
            expected: "a positive whole number of pixels",
            found: describe(other),
        }),
    }
}

/// A matrix's `rows` or `cols`.
fn count(m: &Yaml, key: &str, name: &str) -> Result<u64, CalibrationError> {
    let path = format!("{key}.{name}");
    match require(m, name, &path)? {
        Yaml::Integer(i) if *i >= 0 => Ok(*i as u64),
        other => Err(CalibrationError::WrongType { key: path, expected: "a whole number", found: describe(other) }),
    }
}

/// The `data` of the matrix at `key`, checked against its `rows` × `cols` and, when given, the
/// shape it must have.
fn matrix(doc: &Yaml, key: &str, shape: Option<(u64, u64)>) -> Result<Vec<f64>, CalibrationError> {
    let m = require(doc, key, key)?;
    if !matches!(m, Yaml::Hash(_)) {
        return Err(CalibrationError::WrongType {
            key: key.into(),
            expected: "a mapping of rows, cols and data",
            found: describe(m),
        });
    }
    let rows = count(m, key, "rows")?;
    let cols = count(m, key, "cols")?;
    let path = format!("{key}.data");
    // An empty flow list (`data: []`) is a list; a missing `data` is an error.
    let items = match require(m, "data", &path)? {
        Yaml::Array(items) => items,
        other => {
            return Err(CalibrationError::WrongType {
                key: path,
                expected: "a list of numbers",
                found: describe(other),
            })
        }
    };
    let mut data = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let value = match item {
            Yaml::Integer(n) => *n as f64,
            Yaml::Real(_) => item.as_f64().ok_or_else(|| CalibrationError::WrongType {
                key: format!("{path}[{i}]"),
                expected: "a number",
                found: describe(item),
            })?,
            other => {
                return Err(CalibrationError::WrongType {
                    key: format!("{path}[{i}]"),
                    expected: "a number",
                    found: describe(other),
                })
            }
        };
        if !value.is_finite() {
            return Err(CalibrationError::NotFinite { key: format!("{path}[{i}]"), value });
        }
        data.push(value);
    }
    if rows.checked_mul(cols) != Some(data.len() as u64) {
        return Err(CalibrationError::MatrixSize { key: key.into(), rows, cols, len: data.len() });
    }
    if let Some((expected_rows, expected_cols)) = shape {
        if (rows, cols) != (expected_rows, expected_cols) {
            return Err(CalibrationError::MatrixShape { key: key.into(), rows, cols, expected_rows, expected_cols });
        }
    }
    Ok(data)
}

/// The `[camera]` section of a UAV's config: the camera's calibration, inline or from a ROS
/// `camera_info` file.
///
/// When `camera_info` is set, the file gives the intrinsics and the distortion and the inline
/// keys below are ignored (they are still range-checked, so a typo does not hide there).
/// The defaults are an ideal 1920 × 1080 pinhole with a 90° horizontal field of view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// A ROS `camera_info` YAML file; relative to the config file (see [`Self::resolved`]);
    /// empty: none, the inline keys describe the camera. When set, it wins over them.
    pub camera_info: PathBuf,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along `u`, pixels.
    pub fx: f64,
    /// Focal length along `v`, pixels.
    pub fy: f64,
    /// Principal point `u`, pixels, with the centre of the top-left pixel at 0 (OpenCV / ROS);
    /// the image centre is `(width - 1) / 2`.
    pub cx: f64,
    /// Principal point `v`, pixels, as `cx`.
    pub cy: f64,
    /// plumb_bob distortion `k1 k2 p1 p2 [k3]` (OpenCV's order); empty: none.
    pub distortion: Vec<f64>,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            camera_info: PathBuf::new(),
            width: 1920,
            height: 1080,
            // 90° horizontal field of view: fx = (width / 2) / tan(45°).
            fx: 960.0,
            fy: 960.0,
            cx: 959.5,
            cy: 539.5,
            distortion: Vec::new(),
        }
    }
}

impl CameraConfig {
    /// The camera model this section describes: read from `camera_info` when it is set (a
    /// relative path is taken from the working directory: call [`Self::resolved`] first),
    /// else the inline keys.
    pub fn model(&self) -> Result<CameraModel, CalibrationError> {
        if !self.camera_info.as_os_str().is_empty() {
            return CameraModel::load_camera_info(&self.camera_info);
        }
        let intrinsics =
            Intrinsics { width: self.width, height: self.height, fx: self.fx, fy: self.fy, cx: self.cx, cy: self.cy };
        CameraModel::new(intrinsics, Distortion::plumb_bob(&self.distortion)?)
    }

    /// Paths made absolute against `dir` (the config file's directory).
    pub fn resolved(mut self, dir: &Path) -> Self {
        if !self.camera_info.as_os_str().is_empty() && self.camera_info.is_relative() {
            self.camera_info = dir.join(&self.camera_info);
        }
        self
    }
}

impl Validate for CameraConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("width", f64::from(self.width), 1.0, 100_000.0);
        v.range("height", f64::from(self.height), 1.0, 100_000.0);
        v.range("fx", self.fx, 1.0, 1e7);
        v.range("fy", self.fy, 1.0, 1e7);
        v.range("cx", self.cx, 0.0, f64::from(self.width));
        v.range("cy", self.cy, 0.0, f64::from(self.height));
        v.check(
            "distortion",
            matches!(self.distortion.len(), 0 | 4 | 5),
            format!("{} coefficients: plumb_bob takes 4 or 5 (k1 k2 p1 p2 [k3]), or none", self.distortion.len()),
        );
        v.check("distortion", self.distortion.iter().all(|c| c.is_finite()), "every coefficient must be finite");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(distortion: Distortion) -> CameraModel {
        let intrinsics = Intrinsics { width: 640, height: 480, fx: 500.0, fy: 510.0, cx: 319.5, cy: 239.5 };
        CameraModel::new(intrinsics, distortion).unwrap()
    }

    #[test]
    fn pinhole_is_linear_and_centre_is_the_axis() {
        let m = model(Distortion::None);
        assert_eq!(m.undistort(319.5, 239.5), Some((0.0, 0.0)));
        assert_eq!(m.undistort(819.5, 749.5), Some((1.0, 1.0)));
        assert_eq!(m.distort(1.0, 1.0), (819.5, 749.5));
        assert_eq!(m.undistort(f64::NAN, 0.0), None);
        assert_eq!(m.undistort(0.0, f64::INFINITY), None);
        assert!(m.intrinsics.contains(-0.5, -0.5) && m.intrinsics.contains(639.4, 479.4));
        assert!(!m.intrinsics.contains(639.5, 0.0) && !m.intrinsics.contains(0.0, -0.6));
    }

    #[test]
    fn beyond_the_fold_is_none() {
        // Strong barrel: r_d = r (1 - 0.5 r²) peaks at r = 0.816 (r_d = 0.544); a pixel
        // farther out has no preimage, and the iteration does not settle on one.
        let m = model(Distortion::PlumbBob { k1: -0.5, k2: 0.0, p1: 0.0, p2: 0.0, k3: 0.0 });
        assert!(m.undistort(319.5 + 500.0 * 0.5, 239.5).is_some());
        assert_eq!(m.undistort(319.5 + 500.0 * 0.6, 239.5), None);
        assert_eq!(m.undistort(319.5 + 500.0 * 3.0, 239.5), None);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let d = Distortion::PlumbBob { k1: -0.28, k2: 0.07, p1: 0.003, p2: -0.002, k3: 0.01 };
        let (x, y, h) = (0.4, -0.3, 1e-6);
        let f = |x, y| d.apply(x, y);
        let (ax, ay) = ((f(x + h, y).0 - f(x - h, y).0) / (2.0 * h), (f(x + h, y).1 - f(x - h, y).1) / (2.0 * h));
        let (bx, by) = ((f(x, y + h).0 - f(x, y - h).0) / (2.0 * h), (f(x, y + h).1 - f(x, y - h).1) / (2.0 * h));
        assert!((d.jacobian_det(x, y) - (ax * by - ay * bx)).abs() < 1e-8);
    }

    #[test]
    fn plumb_bob_counts() {
        assert_eq!(Distortion::plumb_bob(&[]).unwrap(), Distortion::None);
        assert_eq!(Distortion::plumb_bob(&[0.0; 5]).unwrap(), Distortion::None);
        assert_eq!(
            Distortion::plumb_bob(&[0.1, 0.2, 0.3, 0.4]).unwrap(),
            Distortion::PlumbBob { k1: 0.1, k2: 0.2, p1: 0.3, p2: 0.4, k3: 0.0 }
        );
        assert!(matches!(Distortion::plumb_bob(&[0.1; 8]), Err(CalibrationError::DistortionLength { len: 8 })));
        assert!(matches!(Distortion::plumb_bob(&[0.1, f64::NAN, 0.0, 0.0]), Err(CalibrationError::NotFinite { .. })));
    }
}
