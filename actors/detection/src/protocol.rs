//! What the detection shell and its child process say to each other (postcard), and the
//! result of one frame.

use serde::{Deserialize, Serialize};

use crate::classes::Label;
use crate::config::Provider;

/// A request to the detector process.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Load the model and warm it up (reply: [`Reply::Warm`]).
    Warm,
    /// Detect on the newest camera frame, waiting up to `wait_ms` for one (reply:
    /// [`Reply::Frame`] or [`Reply::NoFrame`]).
    Next {
        /// How long to wait for a frame, milliseconds.
        wait_ms: u32,
    },
}

/// Test hook: when this environment variable names a file and the file exists, the
/// detector process deletes it and crashes (SIGSEGV) on its next frame, between
/// pre-processing and inference — as a fault inside ONNX Runtime would.
pub const TEST_CRASH_ENV: &str = "GLIDE_DETECTION_TEST_CRASH_FILE";

/// The detector process's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Reply {
    /// The model is loaded and warm.
    Warm(ModelSummary),
    /// One frame's detections.
    Frame(FrameDetections),
    /// No frame arrived within the wait.
    NoFrame,
}

/// What a warm detector runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// The model file.
    pub model: String,
    /// SHA-256 of the model file, hex.
    pub sha256: String,
    /// Input edge, pixels.
    pub input_size: u32,
    /// Class names.
    pub classes: Vec<String>,
    /// The execution provider in use (after any fallback).
    pub provider: Provider,
    /// ONNX Runtime's version.
    pub runtime: String,
    /// Loading and warming took this long, milliseconds.
    pub warmup_ms: f64,
}

/// One detection with the vehicle's meaning of its class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelledDetection {
    /// The model's class index.
    pub class: u16,
    /// What it means to this vehicle (`None`: a class the vehicle ignores).
    pub label: Option<Label>,
    /// Score, 0..1.
    pub score: f32,
    /// (x1, y1, x2, y2), frame pixels.
    pub bbox: [f32; 4],
}

/// Stage times of one frame, microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StageTimes {
    /// Letterbox into the model input.
    pub preprocess_us: u32,
    /// ONNX Runtime.
    pub inference_us: u32,
    /// Decoding and NMS.
    pub postprocess_us: u32,
}

/// The detections of one frame: the compact result handed on to georeferencing and the link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameDetections {
    /// The camera's frame counter.
    pub frame_id: u64,
    /// The frame's capture time, nanoseconds of the host's monotonic clock.
    pub capture_time_ns: u64,
    /// Frame size, pixels.
    pub frame_size: (u32, u32),
    /// The first 8 bytes of the model's SHA-256 (which model saw this).
    pub model_id: u64,
    /// Frames of the camera not processed since the previous result (the detector takes
    /// the newest frame and skips the ones it had no time for).
    pub skipped: u64,
    /// How long each stage took.
    pub times: StageTimes,
    /// Candidates above the score threshold before NMS.
    pub candidates: u32,
    /// The detections kept, best first.
    pub detections: Vec<LabelledDetection>,
}

/// Encode a request.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    postcard::to_stdvec(value).expect("detection messages always serialise")
}

/// Decode a message.
pub fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, String> {
    postcard::from_bytes(bytes).map_err(|e| format!("malformed detection message: {e}"))
}
