//! What the detector's tests share: where scripts/setup put ONNX Runtime and the test
//! models, and the renderer of model (a)'s test images.

#![allow(dead_code, unreachable_pub)]

use std::path::PathBuf;

use glide_detection::DetectionConfig;
use rand::{Rng, SeedableRng};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The ONNX Runtime library: `ORT_DYLIB_PATH`, else where scripts/setup links it.
pub fn library() -> PathBuf {
    let path = std::env::var_os("ORT_DYLIB_PATH")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".tools/onnxruntime/libonnxruntime.so"));
    assert!(path.is_file(), "no ONNX Runtime at {} (run scripts/setup)", path.display());
    path
}

/// A generated model (scripts/make-models, run by scripts/setup).
pub fn model(name: &str) -> PathBuf {
    let path = root().join("models").join(name);
    assert!(path.is_file(), "no model {} (run scripts/setup)", path.display());
    path
}

/// A CPU detector config for `model`, one thread.
pub fn config(model_name: &str) -> DetectionConfig {
    DetectionConfig { enabled: true, model: model(model_name), library: library(), ..DetectionConfig::default() }
}

/// One drawn target: a filled rectangle of a class colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Model (a)'s class: 0 red, 1 green, 2 blue.
    pub class: u16,
    /// (x1, y1, x2, y2), frame pixels, x2 / y2 exclusive.
    pub bbox: [u32; 4],
}

/// The background's grey.
pub const BACKGROUND: u8 = 24;

/// Model (a)'s class colours.
pub const COLOURS: [[u8; 3]; 3] = [[235, 25, 20], [20, 230, 30], [25, 30, 240]];

/// An RGB8 frame of `w x h` with 1–10 non-touching targets of 12–120 px (at least a
/// quarter of the images have one touching a frame edge, where the letterbox padding
/// begins), on a uniform dark background (so a resized edge row is all above model (a)'s
/// threshold or all below it).
pub fn render(seed: u64, w: u32, h: u32) -> (Vec<u8>, Vec<Target>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut img = vec![BACKGROUND; w as usize * h as usize * 3];
    let want = rng.gen_range(1..=10);
    let mut targets: Vec<Target> = Vec::new();
    // Gap between targets, frame pixels: enough to stay apart after a 2/3 downscale.
    const GAP: u32 = 8;
    let mut tries = 0;
    while targets.len() < want && tries < 2000 {
        tries += 1;
        let (tw, th) = (rng.gen_range(12..=120u32), rng.gen_range(12..=120u32));
        if tw >= w || th >= h {
            continue;
        }
        let mut x = rng.gen_range(0..=w - tw);
        let mut y = rng.gen_range(0..=h - th);
        // Push some to an edge.
        if rng.gen_bool(0.3) {
            match rng.gen_range(0..4) {
                0 => x = 0,
                1 => x = w - tw,
                2 => y = 0,
                _ => y = h - th,
            }
        }
        let b = [x, y, x + tw, y + th];
        let clear = targets.iter().all(|t| {
            b[0] >= t.bbox[2] + GAP || t.bbox[0] >= b[2] + GAP || b[1] >= t.bbox[3] + GAP || t.bbox[1] >= b[3] + GAP
        });
        if clear {
            targets.push(Target { class: rng.gen_range(0..3), bbox: b });
        }
    }
    for t in &targets {
        let c = COLOURS[t.class as usize];
        for y in t.bbox[1]..t.bbox[3] {
            for x in t.bbox[0]..t.bbox[2] {
                let i = (y as usize * w as usize + x as usize) * 3;
                img[i..i + 3].copy_from_slice(&c);
            }
        }
    }
    (img, targets)
}
