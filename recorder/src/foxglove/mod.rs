//! Foxglove's well-known schemas as JSON-schema channels, and the messages on them.
//!
//! Foxglove opens `json` channels whose schema is named `foxglove.<Type>` with no set-up:
//! the 3D panel draws grids, scene entities and frames, the map panel location fixes, the
//! log panel logs.

mod base64;
pub mod schemas;
mod types;

pub use base64::encode as base64;
pub use types::*;

use crate::channel::ChannelSpec;

/// The well-known schemas the views use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WellKnown {
    /// `foxglove.LocationFix`.
    LocationFix,
    /// `foxglove.PoseInFrame`.
    PoseInFrame,
    /// `foxglove.FrameTransform`.
    FrameTransform,
    /// `foxglove.Grid`.
    Grid,
    /// `foxglove.SceneUpdate`.
    SceneUpdate,
    /// `foxglove.Log`.
    Log,
    /// `foxglove.CompressedImage`.
    CompressedImage,
    /// `foxglove.ImageAnnotations`.
    ImageAnnotations,
}

impl WellKnown {
    /// The schema's name.
    pub fn name(self) -> &'static str {
        match self {
            WellKnown::LocationFix => "foxglove.LocationFix",
            WellKnown::PoseInFrame => "foxglove.PoseInFrame",
            WellKnown::FrameTransform => "foxglove.FrameTransform",
            WellKnown::Grid => "foxglove.Grid",
            WellKnown::SceneUpdate => "foxglove.SceneUpdate",
            WellKnown::Log => "foxglove.Log",
            WellKnown::CompressedImage => "foxglove.CompressedImage",
            WellKnown::ImageAnnotations => "foxglove.ImageAnnotations",
        }
    }

    /// A view channel of this schema on `topic`.
    pub fn channel(self, topic: &str) -> ChannelSpec {
        let schema = match self {
            WellKnown::LocationFix => schemas::location_fix(),
            WellKnown::PoseInFrame => schemas::pose_in_frame(),
            WellKnown::FrameTransform => schemas::frame_transform(),
            WellKnown::Grid => schemas::grid(),
            WellKnown::SceneUpdate => schemas::scene_update(),
            WellKnown::Log => schemas::log(),
            WellKnown::CompressedImage => schemas::compressed_image(),
            WellKnown::ImageAnnotations => schemas::image_annotations(),
        };
        ChannelSpec::json_view(topic, self.name(), &schema)
    }
}
