//! Frame → model input: letterbox with a SIMD resize into a reused buffer, then RGB, /255,
//! NCHW `f32` written into the scaled frame's region of the input (the grey border is
//! written once per output buffer and frame size). Nothing of ours is allocated per frame once the frame size is known;
//! `fast_image_resize` recomputes its filter coefficients on every call (small allocations,
//! counted by the `no_alloc` test).

use fast_image_resize::images::{Image, ImageRef};
use fast_image_resize::{FilterType, PixelType, ResizeAlg, ResizeOptions, Resizer};
use glide_messages::shm::PixelFormat;

use crate::letterbox::Letterbox;

/// The grey of the letterbox padding (ultralytics' 114).
pub const PAD_VALUE: u8 = 114;

/// One camera frame, borrowed (from shared memory, a decoded file, a test's buffer).
#[derive(Debug, Clone, Copy)]
pub struct FrameRef<'a> {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Bytes per row (≥ width × 3).
    pub stride: u32,
    /// The pixel layout.
    pub format: PixelFormat,
    /// `stride × height` bytes.
    pub bytes: &'a [u8],
}

/// Why a frame cannot be turned into a model input.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PreprocessError {
    /// Only RGB8 and BGR8 frames are taken.
    #[error("frames must be RGB8 or BGR8; this one is {0:?}")]
    Format(PixelFormat),
    /// The frame has no pixels.
    #[error("empty frame ({0}x{1})")]
    Empty(u32, u32),
    /// The bytes do not fill the stated size.
    #[error("frame of {width}x{height} with stride {stride} needs {needed} bytes, has {actual}")]
    Size {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes per row.
        stride: u32,
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        actual: usize,
    },
    /// The resizer refused (never expected for a validated frame).
    #[error("resize failed: {0}")]
    Resize(String),
}

/// The reused state of the pre-processing.
pub struct Preprocessor {
    size: u32,
    resizer: Resizer,
    options: ResizeOptions,
    /// The frame scaled to its region of the input, RGB8, tightly packed.
    scaled: Vec<u8>,
    /// Tightly packed copy of a frame whose rows are padded (only used for such frames).
    packed: Vec<u8>,
    letterbox: Option<Letterbox>,
    /// The output buffer (address) and letterbox whose padding was last written: the grey
    /// border is written only when either changes.
    padded: Option<(usize, Letterbox)>,
}

impl std::fmt::Debug for Preprocessor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Preprocessor").field("size", &self.size).field("letterbox", &self.letterbox).finish()
    }
}

impl Preprocessor {
    /// A pre-processor for a `size x size` model input. The resize is bilinear
    /// interpolation (OpenCV's `INTER_LINEAR`, what ultralytics uses).
    pub fn new(size: u32) -> Self {
        Self {
            size,
            resizer: Resizer::new(),
            options: ResizeOptions::new().resize_alg(ResizeAlg::Interpolation(FilterType::Bilinear)),
            scaled: Vec::new(),
            packed: Vec::new(),
            letterbox: None,
            padded: None,
        }
    }

    /// The model input edge, pixels.
    pub fn size(&self) -> u32 {
        self.size
    }

    /// Letterbox `frame` into `out` (`3 x size x size` floats, RGB planes, 0..1) and say
    /// where it landed.
    pub fn run(&mut self, frame: &FrameRef<'_>, out: &mut [f32]) -> Result<Letterbox, PreprocessError> {
        let swap = match frame.format {
            PixelFormat::Rgb8 => false,
            PixelFormat::Bgr8 => true,
            other => return Err(PreprocessError::Format(other)),
        };
        let (w, h) = (frame.width, frame.height);
        let lb = Letterbox::new(w, h, self.size).ok_or(PreprocessError::Empty(w, h))?;
        let row = w as usize * 3;
        let needed = (frame.stride as usize).max(row) * (h as usize - 1) + row;
        if (frame.stride as usize) < row || frame.bytes.len() < needed {
            return Err(PreprocessError::Size {
                width: w,
                height: h,
                stride: frame.stride,
                needed,
                actual: frame.bytes.len(),
            });
        }
        assert_eq!(out.len(), 3 * self.size as usize * self.size as usize, "the input buffer is the model's");
        self.letterbox = Some(lb);
        let src = if frame.stride as usize == row {
            &frame.bytes[..row * h as usize]
        } else {
            self.packed.clear();
            for r in 0..h as usize {
                let start = r * frame.stride as usize;
                self.packed.extend_from_slice(&frame.bytes[start..start + row]);
            }
            &self.packed[..]
        };
        let scaled = if lb.scaled == lb.frame {
            src
        } else {
            self.scaled.resize(lb.scaled.0 as usize * lb.scaled.1 as usize * 3, 0);
            resize(&mut self.resizer, &self.options, src, lb, &mut self.scaled)?;
            &self.scaled[..]
        };
        let key = (out.as_ptr() as usize, lb);
        if self.padded != Some(key) {
            out.fill(f32::from(PAD_VALUE) / 255.0);
            self.padded = Some(key);
        }
        to_planes(scaled, lb, self.size as usize, out, swap);
        Ok(lb)
    }
}

/// Resize `src` (tightly packed RGB8, the frame of `lb`) to the scaled size, into `dst`.
fn resize(
    resizer: &mut Resizer,
    options: &ResizeOptions,
    src: &[u8],
    lb: Letterbox,
    dst: &mut [u8],
) -> Result<(), PreprocessError> {
    let err = |e: &dyn std::fmt::Display| PreprocessError::Resize(e.to_string());
    let src = ImageRef::new(lb.frame.0, lb.frame.1, src, PixelType::U8x3).map_err(|e| err(&e))?;
    let mut dst = Image::from_slice_u8(lb.scaled.0, lb.scaled.1, dst, PixelType::U8x3).map_err(|e| err(&e))?;
    resizer.resize(&src, &mut dst, options).map_err(|e| err(&e))
}

/// The scaled frame (RGB8, or BGR8 with `swap`) into its region of the three f32 planes
/// (R, G, B order, /255) of a `size x size` input. (The zipped iterators carry no bounds
/// checks, so the loop compiles to straight SIMD-friendly code.)
fn to_planes(scaled: &[u8], lb: Letterbox, size: usize, out: &mut [f32], swap: bool) {
    let n = size * size;
    let (r, rest) = out.split_at_mut(n);
    let (g, b) = rest.split_at_mut(n);
    let (r, b) = if swap { (b, r) } else { (r, b) };
    let (sw, sh) = (lb.scaled.0 as usize, lb.scaled.1 as usize);
    const SCALE: f32 = 1.0 / 255.0;
    for (y, src_row) in scaled.chunks_exact(sw * 3).take(sh).enumerate() {
        let at = (y + lb.pad.1 as usize) * size + lb.pad.0 as usize;
        let (r, g, b) = (&mut r[at..at + sw], &mut g[at..at + sw], &mut b[at..at + sw]);
        for (((px, r), g), b) in src_row.chunks_exact(3).zip(r.iter_mut()).zip(g.iter_mut()).zip(b.iter_mut()) {
            *r = f32::from(px[0]) * SCALE;
            *g = f32::from(px[1]) * SCALE;
            *b = f32::from(px[2]) * SCALE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, px: [u8; 3]) -> Vec<u8> {
        px.iter().copied().cycle().take(w as usize * h as usize * 3).collect()
    }

    #[test]
    fn padding_is_grey_and_the_frame_fills_its_region() {
        let bytes = frame(64, 32, [255, 0, 10]);
        let mut pre = Preprocessor::new(32);
        let mut out = vec![0.0; 3 * 32 * 32];
        let f = FrameRef { width: 64, height: 32, stride: 192, format: PixelFormat::Rgb8, bytes: &bytes };
        let lb = pre.run(&f, &mut out).unwrap();
        assert_eq!((lb.scaled, lb.pad), ((32, 16), (0, 8)));
        let at = |c: usize, x: usize, y: usize| out[c * 1024 + y * 32 + x];
        let grey = 114.0 / 255.0;
        assert!((at(0, 5, 2) - grey).abs() < 1e-6 && (at(2, 5, 30) - grey).abs() < 1e-6);
        assert!((at(0, 5, 10) - 1.0).abs() < 1e-6);
        assert!(at(1, 5, 10).abs() < 1e-6);
        assert!((at(2, 5, 10) - 10.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn bgr_frames_are_swapped_and_padded_rows_are_read() {
        let w = 16;
        let stride = w * 3 + 5;
        let mut bytes = vec![0u8; stride as usize * 16];
        for r in 0..16 {
            for x in 0..w as usize {
                bytes[r * stride as usize + x * 3..][..3].copy_from_slice(&[10, 20, 200]);
            }
        }
        let mut pre = Preprocessor::new(16);
        let mut out = vec![0.0; 3 * 16 * 16];
        let f = FrameRef { width: w, height: 16, stride, format: PixelFormat::Bgr8, bytes: &bytes };
        pre.run(&f, &mut out).unwrap();
        assert!((out[0] - 200.0 / 255.0).abs() < 1e-6, "R comes from the third byte of BGR");
        assert!((out[2 * 256 + 255] - 10.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn bad_frames_are_errors() {
        let mut pre = Preprocessor::new(16);
        let mut out = vec![0.0; 3 * 16 * 16];
        let bytes = vec![0u8; 100];
        let mono = FrameRef { width: 10, height: 10, stride: 10, format: PixelFormat::Mono8, bytes: &bytes };
        assert_eq!(pre.run(&mono, &mut out), Err(PreprocessError::Format(PixelFormat::Mono8)));
        let short = FrameRef { width: 10, height: 10, stride: 30, format: PixelFormat::Rgb8, bytes: &bytes };
        assert!(matches!(pre.run(&short, &mut out), Err(PreprocessError::Size { needed: 300, .. })));
        let empty = FrameRef { width: 0, height: 10, stride: 0, format: PixelFormat::Rgb8, bytes: &bytes };
        assert_eq!(pre.run(&empty, &mut out), Err(PreprocessError::Empty(0, 10)));
    }
}
