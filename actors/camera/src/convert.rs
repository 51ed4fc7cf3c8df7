//! Camera pixel formats to RGB8, written straight into the destination slice (the
//! shared-memory loan), any row pitch in and out, nothing allocated per frame (but for
//! the JPEG decoder's own working memory).
//!
//! - [`yuyv_to_rgb8`] and [`nv12_to_rgb8`]: YUV → RGB with ITU-R BT.601 coefficients at
//!   limited ("video") range — Y in 16..=235, U and V in 16..=240 around 128 — which is
//!   what V4L2 UVC cameras deliver unless they say otherwise (`V4L2_COLORSPACE_SRGB` /
//!   `V4L2_YCBCR_ENC_601`, `V4L2_QUANTIZATION_LIM_RANGE`). Values outside the range are
//!   clamped, not rejected. The arithmetic is OpenCV's fixed point (`COLOR_YUV2RGB_YUYV`,
//!   `COLOR_YUV2RGB_NV12`), so the output matches it.
//! - [`MjpegDecoder`]: Motion JPEG through zune-jpeg, decoded into the destination when its
//!   rows are packed, else through a buffer it keeps between frames.
//! - [`Converter`]: any [`Fourcc`] through the right one of them.
//!
//! Every size and length is checked before a byte is written: odd sizes where the format
//! shares chroma between pixels, short rows and truncated buffers are a [`ConvertError`],
//! never a panic.

mod huffman;
mod jpeg;
mod yuv;

pub use jpeg::MjpegDecoder;
pub use yuv::{nv12_to_rgb8, yuyv_to_rgb8};

use crate::Fourcc;

/// One frame as the camera delivered it.
#[derive(Debug, Clone, Copy)]
pub struct RawFrame<'a> {
    /// The bytes (for MJPEG: one JPEG image; trailing bytes are ignored).
    pub data: &'a [u8],
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Bytes from one row to the next (YUYV: of the packed plane; NV12: of both planes,
    /// as single-planar V4L2 lays them out). Ignored for MJPEG.
    pub stride: usize,
}

/// Why a frame could not be converted.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConvertError {
    /// A frame without pixels.
    #[error("empty frame: {width}×{height}")]
    Empty {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The format shares chroma between pixel pairs along a dimension that is odd.
    #[error("{format} needs an even {dimension}, got {value}")]
    OddSize {
        /// The source format.
        format: Fourcc,
        /// `width` or `height`.
        dimension: &'static str,
        /// The odd value.
        value: u32,
    },
    /// Rows closer together than a row's pixels take.
    #[error("{side} stride of {stride} bytes is less than the {min} bytes a row of {width} pixels takes")]
    StrideTooSmall {
        /// `source` or `destination`.
        side: &'static str,
        /// The stride given.
        stride: usize,
        /// The least it may be.
        min: usize,
        /// Pixels per row.
        width: u32,
    },
    /// A buffer shorter than the frame it should hold.
    #[error("{side} holds {len} bytes, the frame needs {need}")]
    Truncated {
        /// `source` or `destination`.
        side: &'static str,
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        need: usize,
    },
    /// A size whose byte count does not fit in memory.
    #[error("a {width}×{height} frame with a stride of {stride} bytes is too large to address")]
    TooLarge {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes per row.
        stride: usize,
    },
    /// The JPEG decoder refused the data.
    #[error("JPEG: {0}")]
    Jpeg(String),
    /// A JPEG whose size is not the frame's.
    #[error("the JPEG is {got_width}×{got_height}, the frame {width}×{height}")]
    JpegSize {
        /// The JPEG's width.
        got_width: usize,
        /// The JPEG's height.
        got_height: usize,
        /// The frame's width.
        width: u32,
        /// The frame's height.
        height: u32,
    },
}

/// Bytes an RGB8 row of `width` pixels takes.
pub fn rgb8_row_bytes(width: u32) -> usize {
    width as usize * 3
}

/// Bytes `rows` rows of `stride` take when the last one needs only `last_row` of them (a
/// buffer may end right after the last row's pixels).
pub(crate) fn span(width: u32, rows: u32, stride: usize, last_row: usize) -> Result<usize, ConvertError> {
    if rows == 0 {
        return Ok(0);
    }
    stride.checked_mul(rows as usize - 1).and_then(|n| n.checked_add(last_row)).ok_or(ConvertError::TooLarge {
        width,
        height: rows,
        stride,
    })
}

/// Check a destination of RGB8 rows for a `width` × `height` frame.
pub(crate) fn check_rgb8_dst(width: u32, height: u32, dst: &[u8], stride: usize) -> Result<(), ConvertError> {
    let min = rgb8_row_bytes(width);
    if stride < min {
        return Err(ConvertError::StrideTooSmall { side: "destination", stride, min, width });
    }
    let need = span(width, height, stride, min)?;
    if dst.len() < need {
        return Err(ConvertError::Truncated { side: "destination", len: dst.len(), need });
    }
    Ok(())
}

/// Refuse a frame without pixels.
pub(crate) fn check_not_empty(width: u32, height: u32) -> Result<(), ConvertError> {
    if width == 0 || height == 0 {
        return Err(ConvertError::Empty { width, height });
    }
    Ok(())
}

/// Refuse sizes `format` cannot carry.
pub(crate) fn check_even(format: Fourcc, width: u32, height: u32) -> Result<(), ConvertError> {
    if format.needs_even_width() && width % 2 == 1 {
        return Err(ConvertError::OddSize { format, dimension: "width", value: width });
    }
    if format.needs_even_height() && height % 2 == 1 {
        return Err(ConvertError::OddSize { format, dimension: "height", value: height });
    }
    Ok(())
}

/// Converts frames of any [`Fourcc`]; keeps the JPEG decoder's buffer between frames.
#[derive(Debug, Default)]
pub struct Converter {
    mjpeg: MjpegDecoder,
}

impl Converter {
    /// A converter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Convert `src`, in `format`, to RGB8 rows of `dst_stride` bytes in `dst`.
    pub fn convert(
        &mut self,
        format: Fourcc,
        src: RawFrame<'_>,
        dst: &mut [u8],
        dst_stride: usize,
    ) -> Result<(), ConvertError> {
        match format {
            Fourcc::Yuyv => yuyv_to_rgb8(src, dst, dst_stride),
            Fourcc::Nv12 => nv12_to_rgb8(src, dst, dst_stride),
            Fourcc::Mjpeg => self.mjpeg.decode(src, dst, dst_stride),
        }
    }
}
