//! Pre- and post-processing allocate nothing of their own per frame once their buffers have
//! grown to the frame and model sizes. The one exception is inside `fast_image_resize`,
//! which recomputes its filter coefficients on every call (about a thousand small
//! allocations for 1080p → 640); the test measures a bare resize call and requires the
//! pre-processing to allocate exactly that and no more. (ONNX Runtime's allocations during
//! inference are its arena's, not counted here.)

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
    // What one bare resize of this frame into this region allocates.
    let resize_allocs = {
        use fast_image_resize::images::{CroppedImageMut, Image, ImageRef};
        use fast_image_resize::{FilterType, PixelType, ResizeAlg, ResizeOptions, Resizer};
        let mut resizer = Resizer::new();
        let options = ResizeOptions::new().resize_alg(ResizeAlg::Interpolation(FilterType::Bilinear));
        let mut canvas = vec![0u8; (s * s * 3) as usize];
        let src = ImageRef::new(w, h, &frames[0], PixelType::U8x3).unwrap();
        let mut img = Image::from_slice_u8(s, s, &mut canvas, PixelType::U8x3).unwrap();
        let mut dst = CroppedImageMut::new(&mut img, lb.pad.0, lb.pad.1, lb.scaled.0, lb.scaled.1).unwrap();
        resizer.resize(&src, &mut dst, &options).unwrap();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        resizer.resize(&src, &mut dst, &options).unwrap();
        ALLOCATIONS.load(Ordering::Relaxed) - before
    };
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for i in 0..30 {
        step(i);
    }
    let allocs = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(allocs, 30 * resize_allocs, "30 frames allocate only what 30 bare resizes do ({resize_allocs} each)");
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..30 {
        decoder.run(&output, layout, &lb, &params).unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed) - before, 0, "decoding allocates nothing");
}
