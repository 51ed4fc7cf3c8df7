//! The detector: a model loaded into ONNX Runtime, and the three stages each frame goes
//! through — pre-processing into the model's input, inference, decoding — callable one by
//! one (so a caller can time each) or together.

use std::collections::BTreeMap;
use std::path::PathBuf;

use ort::value::Tensor;
use sha2::{Digest, Sha256};

use crate::classes::{ClassMap, Label};
use crate::config::{DetectionConfig, Provider};
use crate::decode::{DecodeError, DecodeParams, Decoder, Detection, OutputLayout};
use crate::engine::{self, Engine, EngineError};
use crate::letterbox::Letterbox;
use crate::metadata;
use crate::preprocess::{FrameRef, PreprocessError, Preprocessor};
use crate::protocol::LabelledDetection;

/// Why one frame could not be detected on.
#[derive(Debug, thiserror::Error)]
pub enum DetectError {
    /// The frame is not one the detector takes.
    #[error(transparent)]
    Frame(#[from] PreprocessError),
    /// ONNX Runtime failed while running the model.
    #[error("inference failed: {0}")]
    Inference(String),
    /// The model's output is not a YOLO detection tensor.
    #[error(transparent)]
    Output(#[from] DecodeError),
    /// A stage was called out of order (inference before pre-processing, …).
    #[error("{0} called before a frame was pre-processed")]
    NoFrame(&'static str),
}

/// What the detector knows about its model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// The model file.
    pub path: PathBuf,
    /// SHA-256 of the file, hex (what `sha256sum` prints).
    pub sha256: String,
    /// Input edge, pixels.
    pub input_size: u32,
    /// The input's name.
    pub input_name: String,
    /// The output's name.
    pub output_name: String,
    /// Class names by index (from the model's `names`, else the indices).
    pub names: Vec<String>,
    /// The output layout, once known (after the first inference for a dynamic output).
    pub layout: Option<OutputLayout>,
}

impl ModelInfo {
    /// The first 8 bytes of the hash, the id detection messages carry.
    pub fn hash_id(&self) -> u64 {
        u64::from_str_radix(self.sha256.get(..16).unwrap_or("0"), 16).unwrap_or(0)
    }
}

/// A loaded model and the buffers its frames go through.
pub struct Detector {
    engine: Engine,
    model: ModelInfo,
    pre: Preprocessor,
    input: Tensor<f32>,
    output: Vec<f32>,
    decoder: Decoder,
    params: DecodeParams,
    classes: ClassMap,
    by_name: BTreeMap<String, Label>,
    letterbox: Option<Letterbox>,
    ran: bool,
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector").field("model", &self.model).field("provider", &self.engine.provider).finish()
    }
}

fn model_err(cfg: &DetectionConfig, reason: impl Into<String>) -> EngineError {
    EngineError::Model { path: cfg.model.clone(), reason: reason.into() }
}

impl Detector {
    /// Load ONNX Runtime (once per process), the model of `cfg` and its class map
    /// (`classes`, by model class name). Errors name the file at fault.
    pub fn load(cfg: &DetectionConfig, classes: &BTreeMap<String, Label>) -> Result<Self, EngineError> {
        let env = engine::environment(&engine::library_path(cfg)?)?;
        let bytes =
            std::fs::read(&cfg.model).map_err(|source| EngineError::ModelFile { path: cfg.model.clone(), source })?;
        let sha256 = format!("{:x}", Sha256::digest(&bytes));
        let engine = Engine::new(env, cfg, &bytes)?;
        // What the session says about the model (borrowing it, before it moves).
        let (shape, out_shape, input_name, output_name, imgsz, names_text) = {
            let session = &engine.session;
            let (Some(input), Some(output)) = (session.inputs().first(), session.outputs().first()) else {
                return Err(model_err(cfg, "it has no input or no output"));
            };
            let dims = |o: &ort::value::Outlet| o.dtype().tensor_shape().map(|s| s.to_vec()).unwrap_or_default();
            let meta = session.metadata().ok();
            let custom = |key: &str| meta.as_ref().and_then(|m| m.custom(key));
            (
                dims(input),
                dims(output),
                input.name().to_string(),
                output.name().to_string(),
                custom("imgsz"),
                custom("names"),
            )
        };
        let from_shape = match shape[..] {
            [_, 3, h, w] if h > 0 && h == w => Some(h as u32),
            [_, 3, h, w] if h > 0 && w > 0 => return Err(model_err(cfg, format!("input {shape:?} is not square"))),
            [_, 3, _, _] => None,
            _ => return Err(model_err(cfg, format!("input {shape:?} is not [1, 3, H, W]"))),
        };
        let from_meta =
            imgsz.map(|t| metadata::parse_imgsz(&t)).transpose().map_err(|e| model_err(cfg, e.to_string()))?;
        let input_size = match (from_shape, cfg.input_size) {
            (Some(s), 0) => s,
            (Some(s), c) if c == s => s,
            (Some(s), c) => return Err(model_err(cfg, format!("its input is {s} px but `input_size` says {c}"))),
            (None, 0) => from_meta.ok_or_else(|| model_err(cfg, "dynamic input and no `imgsz`: set `input_size`"))?,
            (None, c) => c,
        };
        let layout = if out_shape.iter().all(|&d| d > 0) {
            Some(OutputLayout::of(&out_shape).map_err(|e| model_err(cfg, e.to_string()))?)
        } else {
            None
        };
        let names = match names_text {
            Some(t) => metadata::parse_names(&t).map_err(|e| model_err(cfg, e.to_string()))?,
            None => layout.map(|l| (0..l.classes).map(|i| i.to_string()).collect()).unwrap_or_default(),
        };
        if let Some(l) = layout {
            if !names.is_empty() && names.len() != l.classes {
                return Err(model_err(
                    cfg,
                    format!("`names` lists {} classes, the output has {}", names.len(), l.classes),
                ));
            }
        }
        let model = ModelInfo { path: cfg.model.clone(), sha256, input_size, input_name, output_name, names, layout };
        let s = input_size as usize;
        let input = Tensor::from_array(([1usize, 3, s, s], vec![0.0f32; 3 * s * s]))
            .map_err(|e| model_err(cfg, format!("allocating the input: {e}")))?;
        let (classes_map, missing) = ClassMap::new(&model.names, classes);
        if !missing.is_empty() {
            tracing::warn!(model = %cfg.model.display(), ?missing, "the class map names classes this model does not have");
        }
        tracing::info!(
            model = %cfg.model.display(), sha256 = %model.sha256, input = input_size,
            provider = engine.provider.as_str(), classes = model.names.len(), "detector loaded"
        );
        Ok(Self {
            engine,
            model,
            pre: Preprocessor::new(input_size),
            input,
            output: Vec::new(),
            decoder: Decoder::new(),
            params: cfg.decode_params(),
            classes: classes_map,
            by_name: classes.clone(),
            letterbox: None,
            ran: false,
        })
    }

    /// The model.
    pub fn model(&self) -> &ModelInfo {
        &self.model
    }

    /// The execution provider in use.
    pub fn provider(&self) -> Provider {
        self.engine.provider
    }

    /// The class map.
    pub fn classes(&self) -> &ClassMap {
        &self.classes
    }

    /// Candidates that passed the score threshold on the last frame, before NMS.
    pub fn candidates(&self) -> usize {
        self.decoder.passed()
    }

    /// Stage 1: letterbox `frame` into the model's input.
    pub fn preprocess(&mut self, frame: &FrameRef<'_>) -> Result<(), DetectError> {
        let (_, input) = self.input.extract_tensor_mut();
        self.letterbox = Some(self.pre.run(frame, input)?);
        self.ran = false;
        Ok(())
    }

    /// Stage 2: run the model on the pre-processed input.
    pub fn infer(&mut self) -> Result<(), DetectError> {
        if self.letterbox.is_none() {
            return Err(DetectError::NoFrame("inference"));
        }
        let outputs = self
            .engine
            .session
            .run(ort::inputs![self.model.input_name.as_str() => &self.input])
            .map_err(|e| DetectError::Inference(e.to_string()))?;
        let value = &outputs[self.model.output_name.as_str()];
        let (shape, data) = value.try_extract_tensor::<f32>().map_err(|e| DetectError::Inference(e.to_string()))?;
        let layout = OutputLayout::of(shape)?;
        if !self.model.names.is_empty() && self.model.names.len() != layout.classes {
            return Err(DecodeError::Shape(shape.to_vec()).into());
        }
        self.output.clear();
        self.output.extend_from_slice(data);
        drop(outputs);
        if self.model.layout != Some(layout) {
            if self.model.names.is_empty() {
                self.model.names = (0..layout.classes).map(|i| i.to_string()).collect();
                self.classes = ClassMap::new(&self.model.names, &self.by_name).0;
            }
            self.model.layout = Some(layout);
        }
        self.ran = true;
        Ok(())
    }

    /// Stage 3: decode the last inference's output into frame-pixel detections.
    pub fn postprocess(&mut self) -> Result<&[Detection], DetectError> {
        let (Some(lb), Some(layout), true) = (self.letterbox, self.model.layout, self.ran) else {
            return Err(DetectError::NoFrame("decoding"));
        };
        Ok(self.decoder.run(&self.output, layout, &lb, &self.params)?)
    }

    /// Stage 3 with the vehicle's meaning of each class: the detections appended to `out`.
    pub fn postprocess_labelled(&mut self, out: &mut Vec<LabelledDetection>) -> Result<(), DetectError> {
        let (Some(lb), Some(layout), true) = (self.letterbox, self.model.layout, self.ran) else {
            return Err(DetectError::NoFrame("decoding"));
        };
        let found = self.decoder.run(&self.output, layout, &lb, &self.params)?;
        out.extend(found.iter().map(|d| LabelledDetection {
            class: d.class,
            label: self.classes.label(d.class),
            score: d.score,
            bbox: d.bbox,
        }));
        Ok(())
    }

    /// All three stages on `frame`.
    pub fn detect(&mut self, frame: &FrameRef<'_>) -> Result<&[Detection], DetectError> {
        self.preprocess(frame)?;
        self.infer()?;
        self.postprocess()
    }

    /// Run the model `runs` times on a grey frame: the first inference is where a provider
    /// builds its kernels (TensorRT: the engine), and it checks the output's shape.
    pub fn warm_up(&mut self, runs: u32) -> Result<(), DetectError> {
        let s = self.model.input_size;
        let grey = vec![crate::preprocess::PAD_VALUE; s as usize * s as usize * 3];
        let frame = FrameRef {
            width: s,
            height: s,
            stride: s * 3,
            format: glide_messages::shm::PixelFormat::Rgb8,
            bytes: &grey,
        };
        for _ in 0..runs.max(1) {
            self.detect(&frame)?;
        }
        Ok(())
    }
}
