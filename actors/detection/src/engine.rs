//! ONNX Runtime: the library loaded once per process from a named file, and a session
//! on the configured execution provider with a logged fallback to the CPU.
//!
//! `ort` is built with `load-dynamic` and no `api-N` feature: it asks the library for API
//! 17, so it runs on any ONNX Runtime from 1.17 on (JetPack's builds lag PyPI's). Nothing
//! is downloaded. An `ort` call before the library is loaded would try to load one
//! implicitly and panic when it is missing; every entry point here goes through
//! [`environment`] first, which returns an error naming the path instead.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use ort::environment::Environment;
use ort::session::builder::GraphOptimizationLevel;
use ort::session::Session;

use crate::config::{DetectionConfig, Provider};

/// The environment variable naming the ONNX Runtime library when the config does not.
pub const LIBRARY_ENV: &str = "ORT_DYLIB_PATH";

/// Why the detector's engine cannot start.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// Neither the config nor the environment names the library.
    #[error("no ONNX Runtime library: set `detection.library` or {LIBRARY_ENV} (scripts/setup installs one as {SETUP_LIBRARY})")]
    NoLibrary,
    /// The library is missing, not a shared library, not ONNX Runtime or too old.
    #[error("loading ONNX Runtime from {path}: {reason}")]
    Library {
        /// The file tried.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The process already runs another ONNX Runtime (one per process).
    #[error("ONNX Runtime is already loaded from {loaded} in this process; cannot load {wanted}")]
    OtherLibrary {
        /// The library in use.
        loaded: PathBuf,
        /// The one asked for.
        wanted: PathBuf,
    },
    /// The model file cannot be read.
    #[error("reading model {path}: {source}")]
    ModelFile {
        /// The model.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// ONNX Runtime refused the model or a session option.
    #[error("ONNX Runtime session for {path}: {reason}")]
    Session {
        /// The model.
        path: PathBuf,
        /// ONNX Runtime's message.
        reason: String,
    },
    /// The model is not a detector this crate decodes.
    #[error("model {path} is not a YOLOv8 / YOLO11 detector: {reason}")]
    Model {
        /// The model.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
}

static ENVIRONMENT: OnceLock<(PathBuf, Environment)> = OnceLock::new();
static LOADING: Mutex<()> = Mutex::new(());

/// Where scripts/setup links the library, relative to the project root.
pub const SETUP_LIBRARY: &str = ".tools/onnxruntime/libonnxruntime.so";

/// The library `cfg` names, else `ORT_DYLIB_PATH`, else the one scripts/setup installed
/// into the project this executable was built in (`target/<profile>/glide` → the root's
/// [`SETUP_LIBRARY`]).
pub fn library_path(cfg: &DetectionConfig) -> Result<PathBuf, EngineError> {
    if !cfg.library.as_os_str().is_empty() {
        return Ok(cfg.library.clone());
    }
    if let Some(v) = std::env::var_os(LIBRARY_ENV).filter(|v| !v.is_empty()) {
        return Ok(PathBuf::from(v));
    }
    let exe = std::env::current_exe().ok();
    exe.iter()
        .flat_map(|e| e.ancestors().skip(1).take(4))
        .map(|dir| dir.join(SETUP_LIBRARY))
        .find(|p| p.is_file())
        .ok_or(EngineError::NoLibrary)
}

/// This process's ONNX Runtime environment, loading the library at `path` the first time.
/// Later calls must name the same file.
pub fn environment(path: &Path) -> Result<&'static Environment, EngineError> {
    let fail = |reason: String| EngineError::Library { path: path.to_path_buf(), reason };
    if !path.is_file() {
        return Err(fail("no such file".into()));
    }
    let _guard = LOADING.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((loaded, env)) = ENVIRONMENT.get() {
        return if same_file(loaded, path) {
            Ok(env)
        } else {
            Err(EngineError::OtherLibrary { loaded: loaded.clone(), wanted: path.to_path_buf() })
        };
    }
    let env = ort::init_from(path).map_err(|e| fail(e.to_string()))?.with_name("glide").build();
    let env = env.map_err(|e| fail(e.to_string()))?;
    let version = library_version(path).unwrap_or_else(|| "unknown".into());
    tracing::info!(library = %path.display(), %version, "ONNX Runtime loaded");
    Ok(&ENVIRONMENT.get_or_init(|| (path.to_path_buf(), env)).1)
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// The version the library at `path` reports (`OrtGetApiBase()->GetVersionString()`).
fn library_version(path: &Path) -> Option<String> {
    // SAFETY: the library is already loaded (this only takes another reference to it), and
    // `OrtGetApiBase` is ONNX Runtime's C entry point: no arguments, returns a pointer to a
    // static table whose `GetVersionString` returns a static NUL-terminated string.
    unsafe {
        let lib = libloading::Library::new(path).ok()?;
        let get: libloading::Symbol<'_, unsafe extern "C" fn() -> *const ort::sys::OrtApiBase> =
            lib.get(b"OrtGetApiBase").ok()?;
        let base = get();
        if base.is_null() {
            return None;
        }
        let v = ((*base).GetVersionString)();
        (!v.is_null()).then(|| std::ffi::CStr::from_ptr(v).to_string_lossy().into_owned())
    }
}

/// The version of the ONNX Runtime this process loaded ("unknown" before one is).
pub fn runtime_version() -> String {
    ENVIRONMENT.get().and_then(|(path, _)| library_version(path)).unwrap_or_else(|| "unknown".into())
}

/// A session and what it runs on.
pub struct Engine {
    /// The session.
    pub session: Session,
    /// The provider actually in use (after any fallback).
    pub provider: Provider,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine").field("provider", &self.provider).finish()
    }
}

impl Engine {
    /// A session for the model `bytes` (read from `cfg.model`) on `env`, on `cfg.provider` if ONNX Runtime has it, else
    /// on the CPU (logged as a warning with the reason).
    pub fn new(env: &Environment, cfg: &DetectionConfig, bytes: &[u8]) -> Result<Self, EngineError> {
        let path = &cfg.model;
        let session_err =
            |e: &dyn std::fmt::Display| EngineError::Session { path: path.clone(), reason: e.to_string() };
        let builder = || -> Result<_, EngineError> {
            Session::builder(env)
                .and_then(|b| Ok(b.with_optimization_level(GraphOptimizationLevel::All)?))
                .and_then(|b| Ok(b.with_intra_threads(cfg.intra_threads as usize)?))
                .and_then(|b| Ok(b.with_inter_threads(1)?))
                .and_then(|b| Ok(b.with_parallel_execution(false)?))
                .map_err(|e| session_err(&e))
        };
        let (mut b, provider) = match accelerated(builder()?, cfg) {
            Ok(b) => (b, cfg.provider),
            Err((why, _)) => {
                tracing::warn!(
                    wanted = cfg.provider.as_str(),
                    reason = %why,
                    "execution provider not available: detection falls back to the CPU"
                );
                (builder()?, Provider::Cpu)
            }
        };
        let session = b.commit_from_memory(bytes).map_err(|e| session_err(&e))?;
        Ok(Self { session, provider })
    }
}

type Builder = ort::session::builder::SessionBuilder;

/// Register the accelerated provider of `cfg` (none for the CPU), failing when ONNX
/// Runtime lacks it.
fn accelerated(b: Builder, cfg: &DetectionConfig) -> Result<Builder, (String, ())> {
    use ort::ep::{ExecutionProvider, TensorRT, CUDA};
    let missing = |name: &str| (format!("this ONNX Runtime has no {name} execution provider"), ());
    let cuda = || CUDA::default().with_device_id(cfg.device_id as i32).build().error_on_failure();
    match cfg.provider {
        Provider::Cpu => Ok(b),
        Provider::Cuda => {
            if !CUDA::is_available().unwrap_or(false) {
                return Err(missing("CUDA"));
            }
            b.with_execution_providers([cuda()]).map_err(|e| (e.to_string(), ()))
        }
        Provider::Tensorrt => {
            if !TensorRT::is_available().unwrap_or(false) {
                return Err(missing("TensorRT"));
            }
            let mut trt = TensorRT::default().with_device_id(cfg.device_id as i32).with_fp16(cfg.tensorrt_fp16);
            if !cfg.engine_cache_dir.as_os_str().is_empty() {
                trt = trt
                    .with_engine_cache(true)
                    .with_engine_cache_path(cfg.engine_cache_dir.display())
                    .with_timing_cache(true)
                    .with_timing_cache_path(cfg.engine_cache_dir.display());
            }
            b.with_execution_providers([trt.build().error_on_failure(), cuda()]).map_err(|e| (e.to_string(), ()))
        }
    }
}
