#![no_main]
//! What a detector takes from outside: a model's metadata (`names`, `imgsz`), its output
//! tensor, camera frames with any header, and the shell's requests. None of it panics.

use glide_detection::metadata::{parse_imgsz, parse_names};
use glide_detection::protocol::{decode, Request};
use glide_detection::{DecodeParams, Decoder, FrameRef, Letterbox, OutputLayout, Preprocessor};
use glide_messages::shm::PixelFormat;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = parse_names(&text);
    let _ = parse_imgsz(&text);
    let _ = decode::<Request>(data);
    if data.len() < 12 {
        return;
    }
    // An output tensor: the first bytes pick the layout, the rest are its floats.
    let classes = 1 + usize::from(data[0] % 8);
    let floats: Vec<f32> = data[4..].chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let n = floats.len() / (4 + classes);
    if let Ok(layout) = OutputLayout::of(&[1, 4 + classes as i64, n as i64]) {
        let lb = Letterbox::new(1 + u32::from(data[1]) * 7, 1 + u32::from(data[2]) * 5, 64).unwrap();
        let params = DecodeParams { score_threshold: f32::from(data[3]) / 255.0, iou_threshold: 0.5, max_det: 50 };
        if let Ok(found) = Decoder::new().run(&floats[..layout.len()], layout, &lb, &params) {
            for d in found {
                assert!(d.bbox.iter().all(|v| v.is_finite()));
            }
        }
    }
    // A frame whose header says anything: the pre-processor refuses or fills the input.
    let width = u32::from(data[0]) % 40;
    let height = u32::from(data[1]) % 40;
    let stride = u32::from(data[2]) % 130;
    let format = PixelFormat::from_code(u32::from(data[3] % 4)).unwrap_or(PixelFormat::Rgb8);
    let frame = FrameRef { width, height, stride, format, bytes: &data[4..] };
    let mut input = vec![0.0f32; 3 * 32 * 32];
    let _ = Preprocessor::new(32).run(&frame, &mut input);
});
