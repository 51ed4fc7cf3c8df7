#![no_main]
//! What a camera source takes from outside: the bytes of a frame in any of the camera
//! formats (YUYV, NV12, MJPEG) with any size, row pitch and destination, and image files for
//! a folder replay. None of it panics.

use glide_camera::convert::{nv12_to_rgb8, yuyv_to_rgb8, MjpegDecoder};
use glide_camera::folder::{decode_rgb8, probe};
use glide_camera::RawFrame;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    // The first bytes pick the geometry, the rest is the frame.
    let width = u32::from(data[0]) % 64;
    let height = u32::from(data[1]) % 64;
    let stride = usize::from(data[2]) % 160;
    let dst_stride = usize::from(data[3]) % 200;
    let frame = RawFrame { data: &data[4..], width, height, stride };
    let mut dst = vec![0u8; dst_stride * height as usize];
    let _ = yuyv_to_rgb8(frame, &mut dst, dst_stride);
    let _ = nv12_to_rgb8(frame, &mut dst, dst_stride);
    let _ = MjpegDecoder::new().decode(frame, &mut dst, dst_stride);
    // The whole input as an image file.
    if let Ok((w, h)) = probe(data, 1 << 20) {
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        let _ = decode_rgb8(data, &mut rgb, w as usize * 3, &mut Vec::new());
    }
});
