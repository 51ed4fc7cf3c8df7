//! Object detection on camera frames: a YOLOv8 / YOLO11 ONNX export run through ONNX
//! Runtime, with the pre- and post-processing written here for speed.
//!
//! - [`Letterbox`] and [`Preprocessor`]: a frame (RGB8 / BGR8, read in place) letterboxed
//!   into the model's square input (pad 114, one gain, padding split on both sides) in one
//!   pass: OpenCV's `INTER_LINEAR` sampling straight into the RGB planes /255. (A resize
//!   crate — `fast_image_resize` — into an intermediate image, then a conversion pass, took
//!   twice as long here and allocated its coefficient tables on every call.)
//! - [`Decoder`]: the `[1, 4 + nc, N]` output → class-aware NMS → boxes in frame pixels.
//! - [`Detector`]: the ONNX Runtime session ([`engine`]: the library loaded from a named
//!   file, the execution provider with a CPU fallback) and the three stages.
//! - [`ClassMap`]: what a model class means to the vehicle (victim, obstacle).
//!
//! This is the only crate of the workspace that links `ort`.

#![warn(missing_docs, unreachable_pub)]

mod classes;
mod config;
mod decode;
mod detector;
pub mod engine;
mod letterbox;
pub mod metadata;
mod preprocess;

pub use classes::{obstacle_classes, victim_classes, ClassMap, Label};
pub use config::{DetectionConfig, Provider};
pub use decode::{iou, DecodeError, DecodeParams, Decoder, Detection, OutputLayout};
pub use detector::{DetectError, Detector, ModelInfo};
pub use engine::EngineError;
pub use letterbox::Letterbox;
pub use preprocess::{FrameRef, PreprocessError, Preprocessor, PAD_VALUE};
pub use protocol::{FrameDetections, LabelledDetection, ModelSummary, StageTimes};

#[cfg(feature = "shell")]
pub mod actor;
#[cfg(feature = "shell")]
pub mod host;
pub mod protocol;
