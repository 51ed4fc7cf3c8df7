//! Frame → model input in one pass: the letterbox's bilinear resize with OpenCV's
//! `INTER_LINEAR` sampling (what ultralytics trains and validates with), read straight from
//! the frame (RGB8 or BGR8, any stride) and written as RGB planes /255 into the scaled
//! frame's region of the NCHW `f32` input. Only the source rows and columns the filter
//! samples are read (a third of each at 1080p → 640); the grey border is written once per
//! output buffer and frame size; the sampling tables are rebuilt only when the frame size
//! changes, so nothing is allocated per frame.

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
}

/// One output coordinate's two source samples: byte offsets (columns) or row indices
/// (rows), and the second sample's weight.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tap {
    a: usize,
    b: usize,
    w: f32,
}

/// OpenCV's `INTER_LINEAR` taps for `dst` outputs over `src` inputs: the output's centre
/// mapped back (`(d + 0.5) * src / dst - 0.5`), clamped at the borders. `unit` scales the
/// indices (3 bytes a pixel for columns).
fn taps(src: u32, dst: u32, unit: usize, out: &mut Vec<Tap>) {
    out.clear();
    let scale = f64::from(src) / f64::from(dst);
    let last = src as usize - 1;
    out.extend((0..dst).map(|d| {
        let x = ((f64::from(d) + 0.5) * scale - 0.5).max(0.0);
        let i = (x.floor() as usize).min(last);
        let j = (i + 1).min(last);
        let w = if i == last { 0.0 } else { (x - i as f64) as f32 };
        Tap { a: i * unit, b: j * unit, w }
    }));
}

/// The reused state of the pre-processing.
#[derive(Debug)]
pub struct Preprocessor {
    size: u32,
    /// The letterbox the tables are for.
    letterbox: Option<Letterbox>,
    columns: Vec<Tap>,
    rows: Vec<Tap>,
    /// The output buffer (address) and letterbox whose padding was last written.
    padded: Option<(usize, Letterbox)>,
}

impl Preprocessor {
    /// A pre-processor for a `size x size` model input.
    pub fn new(size: u32) -> Self {
        Self { size, letterbox: None, columns: Vec::new(), rows: Vec::new(), padded: None }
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
        let stride = frame.stride as usize;
        let needed = stride.max(row) * (h as usize - 1) + row;
        if stride < row || frame.bytes.len() < needed {
            return Err(PreprocessError::Size {
                width: w,
                height: h,
                stride: frame.stride,
                needed,
                actual: frame.bytes.len(),
            });
        }
        let size = self.size as usize;
        assert_eq!(out.len(), 3 * size * size, "the input buffer is the model's");
        if self.letterbox != Some(lb) {
            taps(w, lb.scaled.0, 3, &mut self.columns);
            taps(h, lb.scaled.1, 1, &mut self.rows);
            self.letterbox = Some(lb);
        }
        let key = (out.as_ptr() as usize, lb);
        if self.padded != Some(key) {
            out.fill(f32::from(PAD_VALUE) / 255.0);
            self.padded = Some(key);
        }
        let n = size * size;
        let (r, rest) = out.split_at_mut(n);
        let (g, b) = rest.split_at_mut(n);
        let (r, b) = if swap { (b, r) } else { (r, b) };
        let sw = lb.scaled.0 as usize;
        const SCALE: f32 = 1.0 / 255.0;
        for (y, t) in self.rows.iter().enumerate() {
            let top = &frame.bytes[t.a * stride..t.a * stride + row];
            let at = (y + lb.pad.1 as usize) * size + lb.pad.0 as usize;
            let (r, g, b) = (&mut r[at..at + sw], &mut g[at..at + sw], &mut b[at..at + sw]);
            let planes = r.iter_mut().zip(g.iter_mut()).zip(b.iter_mut());
            if t.w == 0.0 {
                // A row the filter samples exactly (every row at an odd integer downscale).
                for (((r, g), b), c) in planes.zip(&self.columns) {
                    let px = |k: usize| {
                        let (p, q) = (f32::from(top[c.a + k]), f32::from(top[c.b + k]));
                        (p + (q - p) * c.w) * SCALE
                    };
                    (*r, *g, *b) = (px(0), px(1), px(2));
                }
            } else {
                let bottom = &frame.bytes[t.b * stride..t.b * stride + row];
                let wy = t.w;
                for (((r, g), b), c) in planes.zip(&self.columns) {
                    let px = |k: usize| {
                        let (p, q) = (f32::from(top[c.a + k]), f32::from(top[c.b + k]));
                        let (u, v) = (f32::from(bottom[c.a + k]), f32::from(bottom[c.b + k]));
                        let upper = p + (q - p) * c.w;
                        let lower = u + (v - u) * c.w;
                        (upper + (lower - upper) * wy) * SCALE
                    };
                    (*r, *g, *b) = (px(0), px(1), px(2));
                }
            }
        }
        Ok(lb)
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
    fn the_resize_samples_as_opencv_inter_linear_does() {
        // 12 x 6 → 8 x 4 (scale 1.5), the reference from OpenCV 4.12's cv2.resize with
        // INTER_LINEAR on the same pixels (it rounds to u8: within one level).
        let (w, h) = (12u32, 6u32);
        let mut img = vec![0u8; (w * h * 3) as usize];
        for y in 0..h as usize {
            for x in 0..w as usize {
                for c in 0..3 {
                    img[(y * w as usize + x) * 3 + c] = ((x * 37 + y * 59 + c * 13 + (x * y) % 7 * 11) % 256) as u8;
                }
            }
        }
        let red = [
            [25, 84, 144, 156, 146, 48, 107, 167],
            [117, 202, 80, 73, 122, 148, 185, 82],
            [194, 97, 90, 142, 198, 201, 69, 120],
            [95, 123, 175, 107, 82, 110, 137, 69],
        ];
        let blue = [
            [51, 110, 154, 166, 172, 74, 133, 145],
            [143, 84, 90, 83, 148, 174, 67, 60],
            [124, 75, 116, 120, 160, 67, 95, 146],
            [73, 149, 153, 37, 44, 120, 163, 95],
        ];
        let mut pre = Preprocessor::new(8);
        let mut out = vec![0.0; 3 * 64];
        let f = FrameRef { width: w, height: h, stride: w * 3, format: PixelFormat::Rgb8, bytes: &img };
        let lb = pre.run(&f, &mut out).unwrap();
        assert_eq!((lb.scaled, lb.pad), ((8, 4), (0, 2)));
        for y in 0..4 {
            for x in 0..8 {
                let at = (y + 2) * 8 + x;
                assert!((out[at] * 255.0 - red[y][x] as f32).abs() <= 1.0, "R ({x}, {y}): {}", out[at] * 255.0);
                let b = out[128 + at] * 255.0;
                assert!((b - blue[y][x] as f32).abs() <= 1.0, "B ({x}, {y}): {b}");
            }
        }
    }

    #[test]
    fn odd_integer_downscales_sample_single_pixels() {
        let mut t = Vec::new();
        taps(1920, 640, 3, &mut t);
        assert!(t.iter().enumerate().all(|(d, t)| t.w == 0.0 && t.a == (3 * d + 1) * 3), "{:?}", &t[..3]);
        taps(1280, 640, 1, &mut t);
        assert!(t.iter().enumerate().all(|(d, t)| t.w == 0.5 && t.a == 2 * d), "{:?}", &t[..3]);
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
