//! YUYV and NV12 → RGB8, ITU-R BT.601 at limited range, in OpenCV's fixed point:
//!
//! ```text
//! R = 1.164 (Y − 16)                 + 1.596 (V − 128)
//! G = 1.164 (Y − 16) − 0.391 (U − 128) − 0.813 (V − 128)
//! B = 1.164 (Y − 16) + 2.018 (U − 128)
//! ```
//!
//! each coefficient × 2²⁰, rounded half up, clamped to 0..=255 (Y below 16 counts as 16).

use super::{check_even, check_not_empty, check_rgb8_dst, span, ConvertError, RawFrame};
use crate::Fourcc;

const SHIFT: u32 = 20;
/// 255 / 219 (Y's 16..=235 onto 0..=255).
const CY: i32 = 1_220_542;
/// V's weight in R.
const CVR: i32 = 1_673_527;
/// V's weight in G.
const CVG: i32 = -852_492;
/// U's weight in G.
const CUG: i32 = -409_993;
/// U's weight in B.
const CUB: i32 = 2_116_026;
/// Rounds the final shift half up.
const HALF: i32 = 1 << (SHIFT - 1);

/// The chroma terms of R, G and B (rounding included) for one U, V pair.
#[inline(always)]
fn chroma(u: u8, v: u8) -> [i32; 3] {
    let (u, v) = (i32::from(u) - 128, i32::from(v) - 128);
    [HALF + CVR * v, HALF + CVG * v + CUG * u, HALF + CUB * u]
}

/// One RGB pixel from its luma and its pair's chroma terms.
#[inline(always)]
fn put(out: &mut [u8], y: u8, c: [i32; 3]) {
    let y = (i32::from(y) - 16).max(0) * CY;
    for (o, c) in out.iter_mut().zip(c) {
        *o = ((y + c) >> SHIFT).clamp(0, 255) as u8;
    }
}

/// YUYV (`Y0 U Y1 V` per pixel pair, rows of `src.stride` bytes) → RGB8 rows of
/// `dst_stride` bytes in `dst`. The width must be even.
pub fn yuyv_to_rgb8(src: RawFrame<'_>, dst: &mut [u8], dst_stride: usize) -> Result<(), ConvertError> {
    let RawFrame { data, width, height, stride } = src;
    check_not_empty(width, height)?;
    check_even(Fourcc::Yuyv, width, height)?;
    let row = width as usize * 2;
    if stride < row {
        return Err(ConvertError::StrideTooSmall { side: "source", stride, min: row, width });
    }
    let need = span(width, height, stride, row)?;
    if data.len() < need {
        return Err(ConvertError::Truncated { side: "source", len: data.len(), need });
    }
    check_rgb8_dst(width, height, dst, dst_stride)?;
    let out_row = width as usize * 3;
    for y in 0..height as usize {
        let s = &data[y * stride..y * stride + row];
        let d = &mut dst[y * dst_stride..y * dst_stride + out_row];
        for (s, d) in s.chunks_exact(4).zip(d.chunks_exact_mut(6)) {
            let c = chroma(s[1], s[3]);
            put(&mut d[..3], s[0], c);
            put(&mut d[3..], s[2], c);
        }
    }
    Ok(())
}

/// NV12 (a Y plane of `height` rows, then the interleaved `U V` plane of `height / 2` rows,
/// both `src.stride` bytes a row, as single-planar V4L2 lays them out) → RGB8 rows of
/// `dst_stride` bytes in `dst`. Width and height must be even.
pub fn nv12_to_rgb8(src: RawFrame<'_>, dst: &mut [u8], dst_stride: usize) -> Result<(), ConvertError> {
    let RawFrame { data, width, height, stride } = src;
    check_not_empty(width, height)?;
    check_even(Fourcc::Nv12, width, height)?;
    let row = width as usize;
    if stride < row {
        return Err(ConvertError::StrideTooSmall { side: "source", stride, min: row, width });
    }
    // The Y plane's full rows, then the chroma plane up to its last row's samples.
    let luma = span(width, height, stride, stride)?;
    let need = span(width, height / 2, stride, row)?.checked_add(luma).ok_or(ConvertError::TooLarge {
        width,
        height,
        stride,
    })?;
    if data.len() < need {
        return Err(ConvertError::Truncated { side: "source", len: data.len(), need });
    }
    check_rgb8_dst(width, height, dst, dst_stride)?;
    let (luma, chroma_plane) = data.split_at(luma);
    let out_row = width as usize * 3;
    for y in 0..height as usize {
        let ys = &luma[y * stride..y * stride + row];
        let uv = &chroma_plane[(y / 2) * stride..(y / 2) * stride + row];
        let d = &mut dst[y * dst_stride..y * dst_stride + out_row];
        for ((ys, uv), d) in ys.chunks_exact(2).zip(uv.chunks_exact(2)).zip(d.chunks_exact_mut(6)) {
            let c = chroma(uv[0], uv[1]);
            put(&mut d[..3], ys[0], c);
            put(&mut d[3..], ys[1], c);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A YUYV frame of one colour.
    fn yuyv(width: u32, height: u32, stride: usize, [y, u, v]: [u8; 3]) -> Vec<u8> {
        let mut f = vec![0xAA; stride * height as usize];
        for r in 0..height as usize {
            for p in f[r * stride..r * stride + width as usize * 2].chunks_exact_mut(4) {
                p.copy_from_slice(&[y, u, y, v]);
            }
        }
        f
    }

    /// An NV12 frame of one colour.
    fn nv12(width: u32, height: u32, stride: usize, [y, u, v]: [u8; 3]) -> Vec<u8> {
        let h = height as usize;
        let mut f = vec![0xAA; stride * (h + h / 2)];
        for r in 0..h {
            f[r * stride..r * stride + width as usize].fill(y);
        }
        for r in h..h + h / 2 {
            for p in f[r * stride..r * stride + width as usize].chunks_exact_mut(2) {
                p.copy_from_slice(&[u, v]);
            }
        }
        f
    }

    /// Every pixel of RGB8 rows, padding excluded.
    fn pixels(dst: &[u8], width: u32, height: u32, stride: usize) -> Vec<[u8; 3]> {
        (0..height as usize)
            .flat_map(|r| dst[r * stride..r * stride + width as usize * 3].chunks_exact(3))
            .map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    /// Hand-computed from the formula in the module doc (rounded to nearest):
    /// - white Y 235: 1.164 × 219 = 254.9 → 255 on every channel;
    /// - black Y 16: 0;
    /// - grey Y 126: 1.164 × 110 = 128.0 → 128;
    /// - BT.601's limited-range red (Y 81, U 90, V 240): R = 1.164 × 65 + 1.596 × 112 =
    ///   254.4 → 254; G = 75.7 + 0.391 × 38 − 0.813 × 112 = −0.5 → 0;
    ///   B = 75.7 − 2.018 × 38 = −1.0 → 0;
    /// - Y below 16 is black, above 235 saturates;
    /// - extreme chroma (Y 128, U 255, V 0) clamps, never wraps: R = 130.4 − 1.596 × 128 →
    ///   0, G = 130.4 − 0.391 × 127 + 0.813 × 128 = 184.8 → 185, B = 130.4 + 2.018 × 127 → 255.
    const CASES: [([u8; 3], [u8; 3]); 7] = [
        ([235, 128, 128], [255, 255, 255]),
        ([16, 128, 128], [0, 0, 0]),
        ([126, 128, 128], [128, 128, 128]),
        ([81, 90, 240], [254, 0, 0]),
        ([0, 128, 128], [0, 0, 0]),
        ([255, 128, 128], [255, 255, 255]),
        ([128, 255, 0], [0, 185, 255]),
    ];

    #[test]
    fn yuyv_known_colours_with_padded_rows() {
        for (yuv, rgb) in CASES {
            let (w, h) = (6, 3);
            let src = yuyv(w, h, 16, yuv);
            let mut dst = vec![7u8; 20 * h as usize];
            yuyv_to_rgb8(RawFrame { data: &src, width: w, height: h, stride: 16 }, &mut dst, 20).unwrap();
            assert!(pixels(&dst, w, h, 20).iter().all(|p| *p == rgb), "{yuv:?} → {:?}", &dst[..3]);
            // The destination's row padding is left alone.
            assert!(dst[18..20].iter().all(|&b| b == 7));
        }
    }

    #[test]
    fn nv12_known_colours_with_padded_rows() {
        for (yuv, rgb) in CASES {
            let (w, h) = (4, 4);
            let src = nv12(w, h, 8, yuv);
            let mut dst = vec![0u8; 12 * h as usize];
            nv12_to_rgb8(RawFrame { data: &src, width: w, height: h, stride: 8 }, &mut dst, 12).unwrap();
            assert!(pixels(&dst, w, h, 12).iter().all(|p| *p == rgb), "{yuv:?} → {:?}", &dst[..3]);
        }
    }

    #[test]
    fn each_pixel_keeps_its_own_luma() {
        // Two pixels sharing grey chroma: black then white.
        let src = [16, 128, 235, 128];
        let mut dst = [0u8; 6];
        yuyv_to_rgb8(RawFrame { data: &src, width: 2, height: 1, stride: 4 }, &mut dst, 6).unwrap();
        assert_eq!(dst, [0, 0, 0, 255, 255, 255]);
    }

    #[test]
    fn odd_sizes_are_refused() {
        let src = [0u8; 64];
        let mut dst = [0u8; 64];
        let e = yuyv_to_rgb8(RawFrame { data: &src, width: 3, height: 2, stride: 6 }, &mut dst, 9).unwrap_err();
        assert_eq!(e, ConvertError::OddSize { format: Fourcc::Yuyv, dimension: "width", value: 3 });
        assert_eq!(e.to_string(), "YUYV needs an even width, got 3");
        // YUYV's rows are independent: an odd height is fine.
        yuyv_to_rgb8(RawFrame { data: &src, width: 2, height: 3, stride: 4 }, &mut dst, 6).unwrap();
        let e = nv12_to_rgb8(RawFrame { data: &src, width: 2, height: 3, stride: 2 }, &mut dst, 6).unwrap_err();
        assert_eq!(e, ConvertError::OddSize { format: Fourcc::Nv12, dimension: "height", value: 3 });
        let e = nv12_to_rgb8(RawFrame { data: &src, width: 0, height: 2, stride: 2 }, &mut dst, 6).unwrap_err();
        assert_eq!(e, ConvertError::Empty { width: 0, height: 2 });
    }

    #[test]
    fn short_strides_and_truncated_buffers_are_refused() {
        let src = yuyv(4, 2, 8, [100, 100, 100]);
        let mut dst = vec![0u8; 24];
        let frame = |data, stride| RawFrame { data, width: 4, height: 2, stride };
        assert_eq!(
            yuyv_to_rgb8(frame(&src, 6), &mut dst, 12).unwrap_err(),
            ConvertError::StrideTooSmall { side: "source", stride: 6, min: 8, width: 4 }
        );
        assert_eq!(
            yuyv_to_rgb8(frame(&src[..15], 8), &mut dst, 12).unwrap_err(),
            ConvertError::Truncated { side: "source", len: 15, need: 16 }
        );
        assert_eq!(
            yuyv_to_rgb8(frame(&src, 8), &mut dst, 11).unwrap_err(),
            ConvertError::StrideTooSmall { side: "destination", stride: 11, min: 12, width: 4 }
        );
        assert_eq!(
            yuyv_to_rgb8(frame(&src, 8), &mut dst[..23], 12).unwrap_err(),
            ConvertError::Truncated { side: "destination", len: 23, need: 24 }
        );
        // NV12: the chroma plane's last row may end right after its samples.
        let src = nv12(4, 2, 6, [100, 100, 100]);
        let mut dst = vec![0u8; 24];
        let frame = |data| RawFrame { data, width: 4, height: 2, stride: 6 };
        nv12_to_rgb8(frame(&src[..16]), &mut dst, 12).unwrap();
        assert_eq!(
            nv12_to_rgb8(frame(&src[..15]), &mut dst, 12).unwrap_err(),
            ConvertError::Truncated { side: "source", len: 15, need: 16 }
        );
        let huge = RawFrame { data: &src, width: 2, height: 4, stride: usize::MAX / 2 };
        assert!(matches!(nv12_to_rgb8(huge, &mut dst, 6).unwrap_err(), ConvertError::TooLarge { .. }));
    }
}
