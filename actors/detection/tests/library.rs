//! ONNX Runtime's library: a missing or wrong file is an error naming it, never a panic;
//! once one is loaded, the process keeps it. (Its own test binary: what it loads stays
//! loaded for the process.)

mod common;

use std::path::PathBuf;

use glide_detection::{engine, DetectionConfig, EngineError};

#[test]
fn missing_and_wrong_libraries_are_clear_errors() {
    let missing = PathBuf::from("/nonexistent/libonnxruntime.so.1.31.1");
    let e = engine::environment(&missing).unwrap_err();
    assert!(matches!(e, EngineError::Library { .. }), "{e}");
    assert!(e.to_string().contains("/nonexistent/libonnxruntime.so.1.31.1"), "{e}");

    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("libonnxruntime.so");
    std::fs::write(&text, "not a shared library").unwrap();
    let e = engine::environment(&text).unwrap_err();
    assert!(e.to_string().contains(&text.display().to_string()), "{e}");

    // A real shared library that is not ONNX Runtime.
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .into_iter()
        .map(PathBuf::from)
        .find(|p| p.is_file());
    if let Some(libm) = libm {
        let e = engine::environment(&libm).unwrap_err();
        assert!(e.to_string().contains("OrtGetApiBase"), "{e}");
    }

    // A config naming no library, without the environment variable, finds the one
    // scripts/setup installed into the project this executable was built in.
    let cfg = DetectionConfig { enabled: true, model: common::model("squares-640.onnx"), ..Default::default() };
    if std::env::var_os(engine::LIBRARY_ENV).is_none_or(|v| v.is_empty()) {
        let found = engine::library_path(&cfg).unwrap();
        assert_eq!(found.canonicalize().unwrap(), common::root().join(engine::SETUP_LIBRARY).canonicalize().unwrap());
    }

    // The real one loads; another afterwards is refused (one per process).
    let real = common::library();
    engine::environment(&real).unwrap();
    engine::environment(&real).unwrap();
    let e = engine::environment(&text).unwrap_err();
    assert!(matches!(e, EngineError::OtherLibrary { .. }), "{e}");
}
