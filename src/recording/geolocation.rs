//! A UAV's geolocation core-input channels: the core's setup at each start of its actor
//! (the first, and every restart: the core starts afresh from it), every step, and its
//! keyframes (`[recorder] keyframe_every_s`). `glide replay` steps a core through them
//! ([`glide_geolocation::record`]).

use glide_geolocation::record::{FrameInput, GeoSetup, GeoState};
use glide_geolocation::GeoReport;
use glide_recorder::{ChannelId, ChannelSpec, Recorder};

use super::writer::{Output, Writer};

/// The Rust types the channels carry, as their schemas name them.
pub(crate) const SETUP_TYPE: &str = "glide_geolocation::record::GeoSetup";
pub(crate) const STEP_TYPE: &str = "glide_geolocation::record::GeoStep";
pub(crate) const KEYFRAME_TYPE: &str = "glide_geolocation::record::GeoKeyframe";

/// The setup channel of `role`'s geolocation core.
pub(crate) fn setup_topic(role: &str) -> String {
    format!("/{role}/core/geolocation/setup")
}

/// The step channel of `role`'s geolocation core.
pub(crate) fn step_topic(role: &str) -> String {
    format!("/{role}/core/geolocation")
}

/// The keyframe channel of `role`'s geolocation core.
pub(crate) fn keyframe_topic(role: &str) -> String {
    format!("/{role}/core/geolocation/keyframe")
}

/// A [`glide_geolocation::record::GeoKeyframe`] encoded from references.
#[derive(serde::Serialize)]
struct KeyframeRef<'a> {
    t_us: u64,
    setup: &'a GeoSetup,
    state: &'a GeoState,
}

/// A [`glide_geolocation::record::GeoStep`] encoded from references (it decodes as one).
#[derive(serde::Serialize)]
struct StepRef<'a> {
    t_us: u64,
    input: &'a FrameInput,
    outputs: &'a [GeoReport],
}

/// The geolocation core's channels on a recorder.
pub(crate) struct GeoChannels {
    setup: ChannelId,
    steps: ChannelId,
    keyframes: ChannelId,
}

impl GeoChannels {
    /// Register `role`'s geolocation channels on `rec`.
    pub(crate) fn register(rec: &mut Recorder, role: &str) -> Self {
        Self {
            setup: rec.channel(ChannelSpec::core_input(setup_topic(role), SETUP_TYPE)),
            steps: rec.channel(ChannelSpec::core_input(step_topic(role), STEP_TYPE)),
            keyframes: rec.channel(ChannelSpec::core_input(keyframe_topic(role), KEYFRAME_TYPE)),
        }
    }

    /// A fresh core of `setup` started at `t_us`.
    pub(crate) fn started<O: Output>(&self, w: &mut Writer<O>, t_us: u64, setup: &GeoSetup) {
        w.core(t_us, self.setup, setup);
    }

    /// The core was given `input` at `t_us` and reported `outputs`.
    pub(crate) fn step<O: Output>(&self, w: &mut Writer<O>, t_us: u64, input: &FrameInput, outputs: &[GeoReport]) {
        w.core(t_us, self.steps, &StepRef { t_us, input, outputs });
    }

    /// The core of `setup` stood as `state` at `t_us`.
    pub(crate) fn keyframe<O: Output>(&self, w: &mut Writer<O>, t_us: u64, setup: &GeoSetup, state: &GeoState) {
        w.core(t_us, self.keyframes, &KeyframeRef { t_us, setup, state });
    }
}
