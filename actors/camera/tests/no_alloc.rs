//! The raw conversions allocate nothing per frame: the global allocator's count is unchanged
//! over many YUYV and NV12 frames. (MJPEG is left out: zune-jpeg allocates its own working
//! buffers for every frame it decodes.)

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use glide_camera::{Converter, Fourcc, RawFrame};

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
fn yuv_frames_convert_without_allocating() {
    let (w, h) = (640u32, 480u32);
    let yuyv: Vec<u8> = (0..w * h * 2).map(|i| (i * 7 % 251) as u8).collect();
    let nv12: Vec<u8> = (0..w * h * 3 / 2).map(|i| (i * 13 % 253) as u8).collect();
    // A padded destination, as a loan with a wider stride would be.
    let stride = w as usize * 3 + 64;
    let mut dst = vec![0u8; stride * h as usize];
    let mut converter = Converter::new();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..20 {
        let frame = RawFrame { data: &yuyv, width: w, height: h, stride: w as usize * 2 };
        converter.convert(Fourcc::Yuyv, frame, &mut dst, stride).unwrap();
        let frame = RawFrame { data: &nv12, width: w, height: h, stride: w as usize };
        converter.convert(Fourcc::Nv12, frame, &mut dst, stride).unwrap();
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed), before, "allocations during 40 conversions");
}
