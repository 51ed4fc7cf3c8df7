//! The `[detection]` section of a UAV's config.

use std::collections::BTreeMap;
use std::path::PathBuf;

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::classes::Label;

/// Where inference runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Provider {
    /// ONNX Runtime's CPU execution provider.
    Cpu,
    /// NVIDIA CUDA (an ONNX Runtime built with it: `onnxruntime-gpu`, JetPack's build).
    Cuda,
    /// NVIDIA TensorRT, with CUDA for what TensorRT does not take; builds an engine on first
    /// use (minutes on a Jetson), cached in `engine_cache_dir`.
    Tensorrt,
}

impl Provider {
    /// The config spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Provider::Cpu => "cpu",
            Provider::Cuda => "cuda",
            Provider::Tensorrt => "tensorrt",
        }
    }
}

/// How the detector loads and runs its model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionConfig {
    /// Run a detector on this vehicle's camera frames.
    pub enabled: bool,
    /// The ONNX model (a YOLOv8 / YOLO11 detect export), relative to the config file.
    pub model: PathBuf,
    /// The ONNX Runtime shared library (`libonnxruntime.so.1.x`), relative to the config
    /// file; empty: the `ORT_DYLIB_PATH` environment variable.
    pub library: PathBuf,
    /// Model input edge, pixels; 0: from the model (its input shape, else its `imgsz`).
    pub input_size: u32,
    /// Candidates scoring below this are dropped.
    pub score_threshold: f32,
    /// Class-aware NMS: a box overlapping a better one of its class by more than this is dropped.
    pub iou_threshold: f32,
    /// At most this many detections a frame.
    pub max_det: u32,
    /// ONNX Runtime intra-op threads (1 leaves the other cores to the rest of the vehicle).
    pub intra_threads: u32,
    /// Execution provider; one that is not available falls back to the CPU, with a warning.
    pub provider: Provider,
    /// GPU index for `cuda` / `tensorrt`.
    pub device_id: u32,
    /// TensorRT: build the engine in FP16.
    pub tensorrt_fp16: bool,
    /// TensorRT: where built engines are cached (relative to the config file); empty: no cache.
    pub engine_cache_dir: PathBuf,
    /// Inferences on a blank frame before the detector reports warm.
    pub warmup_runs: u32,
    /// The longest loading and warming may take (a TensorRT engine build), seconds.
    pub warmup_timeout_s: f64,
    /// The longest one frame's detection may take before the detector counts as hung, seconds.
    pub frame_timeout_s: f64,
    /// What each model class means for this vehicle, by the model's class name; classes not
    /// named are ignored. Empty: the role's default (the search UAV: `pedestrian` and
    /// `people` are victims; the scout: vehicles, bicycles and people are obstacles).
    pub classes: BTreeMap<String, Label>,
}

impl Default for DetectionConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            model: PathBuf::new(),
            library: PathBuf::new(),
            input_size: 0,
            score_threshold: 0.25,
            iou_threshold: 0.7,
            max_det: 300,
            intra_threads: 1,
            provider: Provider::Cpu,
            device_id: 0,
            tensorrt_fp16: true,
            engine_cache_dir: PathBuf::new(),
            warmup_runs: 2,
            warmup_timeout_s: 900.0,
            frame_timeout_s: 2.0,
            classes: BTreeMap::new(),
        }
    }
}

impl DetectionConfig {
    /// The decoding thresholds.
    pub fn decode_params(&self) -> crate::DecodeParams {
        crate::DecodeParams {
            score_threshold: self.score_threshold,
            iou_threshold: self.iou_threshold,
            max_det: self.max_det as usize,
        }
    }

    /// Paths made absolute against `dir` (the config file's directory).
    pub fn resolved(mut self, dir: &std::path::Path) -> Self {
        for p in [&mut self.model, &mut self.library, &mut self.engine_cache_dir] {
            if !p.as_os_str().is_empty() && p.is_relative() {
                *p = dir.join(&*p);
            }
        }
        self
    }
}

impl Validate for DetectionConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("model", !self.enabled || !self.model.as_os_str().is_empty(), "an enabled detector needs a model file");
        v.range("input_size", f64::from(self.input_size), 0.0, 4096.0);
        v.check(
            "input_size",
            self.input_size.is_multiple_of(32),
            "the model input edge must be a multiple of 32 (or 0)",
        );
        v.range("score_threshold", f64::from(self.score_threshold), 0.0, 1.0);
        v.range("iou_threshold", f64::from(self.iou_threshold), 0.0, 1.0);
        v.range("max_det", f64::from(self.max_det), 1.0, 10_000.0);
        v.range("intra_threads", f64::from(self.intra_threads), 1.0, 256.0);
        v.range("warmup_runs", f64::from(self.warmup_runs), 0.0, 100.0);
        v.range("warmup_timeout_s", self.warmup_timeout_s, 1.0, 7200.0);
        v.range("frame_timeout_s", self.frame_timeout_s, 0.05, 600.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_keys_parse() {
        let mut v = Validator::new();
        DetectionConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let c: DetectionConfig = toml::from_str(
            "enabled = true\nmodel = \"m.onnx\"\nprovider = \"tensorrt\"\n[classes]\npedestrian = \"victim\"\n",
        )
        .unwrap();
        assert_eq!(c.provider, Provider::Tensorrt);
        assert_eq!(c.classes["pedestrian"], Label::Victim);
        assert!(toml::from_str::<DetectionConfig>("provider = \"npu\"\n").is_err());
        let mut v = Validator::new();
        DetectionConfig { enabled: true, input_size: 100, ..Default::default() }.validate(&mut v);
        let keys: Vec<_> = v.into_problems().into_iter().map(|p| p.0).collect();
        assert_eq!(keys, ["model", "input_size"]);
        let r = c.resolved(std::path::Path::new("/etc/glide"));
        assert_eq!(r.model, PathBuf::from("/etc/glide/m.onnx"));
        assert!(r.library.as_os_str().is_empty(), "an empty path stays empty");
    }
}
