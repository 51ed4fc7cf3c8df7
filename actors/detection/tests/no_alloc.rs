//! Pre- and post-processing allocate nothing per frame once their tables and buffers have
//! grown to the frame and model sizes: the global allocator's count is unchanged over many
//! frames. (ONNX Runtime's allocations during inference are its arena's, not counted here.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use glide_detection::{DecodeParams, Decoder, FrameRef, Letterbox, OutputLayout, Preprocessor};
use glide_messages::shm::PixelFormat;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steady_state_frames_allocate_nothing() {
    let (w, h, s) = (1920u32, 1080u32, 640u32);
    let frames: Vec<Vec<u8>> = (0..3u8).map(|k| vec![40 * k + 10; (w * h * 3) as usize]).collect();
    let mut pre = Preprocessor::new(s);
    let mut input = vec![0.0f32; 3 * (s * s) as usize];
    // An output with 200 candidates above the threshold, overlapping in pairs.
    let (nc, n) = (10usize, 8400usize);
    let mut output = vec![0.0f32; (4 + nc) * n];
    for i in 0..200 {
        output[i] = (i % 20) as f32 * 30.0 + 20.0;
        output[n + i] = (i / 20) as f32 * 30.0 + 150.0;
        output[2 * n + i] = 24.0;
        output[3 * n + i] = 24.0;
        output[(4 + i % nc) * n + i] = 0.3 + (i % 7) as f32 * 0.1;
    }
    let layout = OutputLayout::of(&[1, (4 + nc) as i64, n as i64]).unwrap();
    let params = DecodeParams { score_threshold: 0.25, iou_threshold: 0.7, max_det: 300 };
    let lb = Letterbox::new(w, h, s).unwrap();
    let mut decoder = Decoder::new();
    let mut step = |i: usize| {
        let f = FrameRef { width: w, height: h, stride: w * 3, format: PixelFormat::Rgb8, bytes: &frames[i % 3] };
        pre.run(&f, &mut input).unwrap();
        decoder.run(&output, layout, &lb, &params).unwrap().len()
    };
    for i in 0..3 {
        assert!(step(i) > 0);
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for i in 0..30 {
        step(i);
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed) - before, 0, "allocations in 30 steady-state frames");
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..30 {
        decoder.run(&output, layout, &lb, &params).unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed) - before, 0, "decoding allocates nothing");
}
