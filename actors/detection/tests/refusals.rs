//! What the detector refuses, and how: a model that is not a detector, a missing model
//! file, an execution provider this ONNX Runtime lacks (a logged fallback to the CPU).

mod common;

use std::io::Write;
use std::sync::{Arc, Mutex};

use glide_detection::{victim_classes, DetectionConfig, Detector, EngineError, Provider};

#[test]
fn a_model_that_is_not_a_detector_is_refused_by_name() {
    let cfg = common::config("bad-output.onnx");
    let e = Detector::load(&cfg, &victim_classes()).unwrap_err();
    assert!(matches!(e, EngineError::Model { .. }), "{e}");
    let text = e.to_string();
    assert!(text.contains("bad-output.onnx") && text.contains("[1, 3]"), "{text}");
}

#[test]
fn a_missing_model_file_is_refused_by_name() {
    let cfg = DetectionConfig { model: "/nonexistent/model.onnx".into(), ..common::config("squares-640.onnx") };
    let e = Detector::load(&cfg, &victim_classes()).unwrap_err();
    assert!(matches!(e, EngineError::ModelFile { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/model.onnx"), "{e}");
}

/// A log sink the test can read.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn an_unavailable_provider_falls_back_to_the_cpu_and_says_so() {
    let log = Captured::default();
    let writer = log.clone();
    let subscriber = tracing_subscriber::fmt().with_writer(move || writer.clone()).with_ansi(false).finish();
    tracing::subscriber::with_default(subscriber, || {
        for provider in [Provider::Cuda, Provider::Tensorrt] {
            let cfg = DetectionConfig { provider, ..common::config("squares-640.onnx") };
            let det = Detector::load(&cfg, &victim_classes()).unwrap();
            assert_eq!(det.provider(), Provider::Cpu, "this ONNX Runtime (the PyPI CPU wheel) has no {provider:?}");
        }
    });
    let text = String::from_utf8(log.0.lock().unwrap().clone()).unwrap();
    assert!(text.contains("falls back to the CPU"), "{text}");
    assert!(text.contains("wanted=\"cuda\"") && text.contains("wanted=\"tensorrt\""), "{text}");
}
