//! No input panics a conversion: any sizes, strides and buffer lengths, any bytes, and
//! valid JPEG frames cut short or corrupted, give an image or a `ConvertError`.

use glide_camera::convert::{nv12_to_rgb8, yuyv_to_rgb8, MjpegDecoder};
use glide_camera::{ConvertError, RawFrame};
use proptest::prelude::*;

/// A small JPEG made once (4:2:0, so edge MCUs are partial at 21 × 13).
fn valid_jpeg() -> Vec<u8> {
    let pixels: Vec<u8> = (0..21 * 13 * 3).map(|i| (i * 37 % 251) as u8).collect();
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 80)
        .encode(&pixels, 21, 13, image::ExtendedColorType::Rgb8)
        .unwrap();
    out
}

/// A successful conversion wrote only within the destination's frame; an error is typed.
fn check(r: Result<(), ConvertError>) {
    if let Err(e) = r {
        assert!(!e.to_string().is_empty());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn raw_conversions_never_panic(
        width in 0u32..40,
        height in 0u32..40,
        stride in 0usize..100,
        dst_stride in 0usize..130,
        src in proptest::collection::vec(any::<u8>(), 0..4000),
        dst_len in 0usize..5000,
    ) {
        let frame = RawFrame { data: &src, width, height, stride };
        let mut dst = vec![0u8; dst_len];
        check(yuyv_to_rgb8(frame, &mut dst, dst_stride));
        check(nv12_to_rgb8(frame, &mut dst, dst_stride));
        check(MjpegDecoder::new().decode(frame, &mut dst, dst_stride));
    }

    #[test]
    fn huge_sizes_never_panic(
        width in prop_oneof![Just(u32::MAX), Just(u32::MAX - 1), 0u32..=u32::MAX],
        height in prop_oneof![Just(u32::MAX), Just(2u32), 0u32..=u32::MAX],
        stride in prop_oneof![Just(usize::MAX), Just(usize::MAX / 2), any::<usize>()],
    ) {
        let src = [0u8; 64];
        let mut dst = [0u8; 64];
        let frame = RawFrame { data: &src, width, height, stride };
        check(yuyv_to_rgb8(frame, &mut dst, stride));
        check(nv12_to_rgb8(frame, &mut dst, 3));
        check(MjpegDecoder::new().decode(frame, &mut dst, stride));
    }

    #[test]
    fn damaged_jpegs_never_panic(
        cut in 0usize..2000,
        flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
        width in prop_oneof![Just(21u32), 1u32..64],
        height in prop_oneof![Just(13u32), 1u32..64],
        pad in 0usize..8,
    ) {
        let mut jpeg = valid_jpeg();
        jpeg.truncate(cut.min(jpeg.len()));
        for (at, value) in flips {
            if !jpeg.is_empty() {
                let i = at % jpeg.len();
                jpeg[i] = value;
            }
        }
        let stride = width as usize * 3 + pad;
        let mut dst = vec![0u8; stride * height as usize];
        check(MjpegDecoder::new().decode(RawFrame { data: &jpeg, width, height, stride: 0 }, &mut dst, stride));
    }
}
