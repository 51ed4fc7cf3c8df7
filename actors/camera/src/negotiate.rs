//! V4L2 format negotiation, as pure checks: is the asked format offered, did the driver
//! take it as asked (drivers may substitute the nearest size or another format without an
//! error), and what frame layout follows from the driver's answer.

use crate::fourcc::code_name;
use crate::{Fourcc, V4l2Config};

/// The driver's answer to `VIDIOC_S_FMT` (`struct v4l2_pix_format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DriverFormat {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The pixel format's code.
    pub code: u32,
    /// Bytes per row (0: the driver leaves it to the format; always for compressed ones).
    pub bytes_per_line: u32,
    /// Bytes of the largest frame buffer.
    pub size_image: u32,
}

/// The frames the camera will deliver, as the conversion reads them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaptureLayout {
    /// The pixel format.
    pub fourcc: Fourcc,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Bytes from one row to the next (YUYV, NV12; 0 for MJPEG).
    pub stride: usize,
    /// Bytes of a raw frame (YUYV, NV12); for MJPEG the most a frame may take.
    pub frame_bytes: usize,
}

/// Why the camera cannot deliver what the config asks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NegotiationError {
    /// The device does not list the format.
    #[error("the camera does not offer {wanted} (it offers: {})", offered.join(", "))]
    NotOffered {
        /// The format asked.
        wanted: Fourcc,
        /// What it offers, by name.
        offered: Vec<String>,
    },
    /// The driver answered with another format.
    #[error("asked for {wanted}, the driver chose {got}")]
    OtherFormat {
        /// The format asked.
        wanted: Fourcc,
        /// The format chosen, by name.
        got: String,
    },
    /// The driver answered with another size (the camera has no mode of the size asked).
    #[error("asked for {wanted_width}×{wanted_height} {fourcc}, the camera delivers {got_width}×{got_height}")]
    OtherSize {
        /// The format.
        fourcc: Fourcc,
        /// Width asked.
        wanted_width: u32,
        /// Height asked.
        wanted_height: u32,
        /// Width given.
        got_width: u32,
        /// Height given.
        got_height: u32,
    },
    /// Rows shorter than their pixels.
    #[error("the driver's rows of {stride} bytes are shorter than the {min} bytes of {width} {fourcc} pixels")]
    ShortRows {
        /// The format.
        fourcc: Fourcc,
        /// Pixels per row.
        width: u32,
        /// The driver's bytes per row.
        stride: usize,
        /// Bytes the pixels take.
        min: usize,
    },
    /// A frame buffer smaller than a frame.
    #[error("the driver's frame buffers of {size} bytes are smaller than a {fourcc} frame ({need} bytes)")]
    ShortBuffer {
        /// The format.
        fourcc: Fourcc,
        /// The driver's buffer size.
        size: usize,
        /// A frame's size.
        need: usize,
    },
}

/// Check that `wanted` is among the device's `offered` format codes.
pub fn check_offered(wanted: Fourcc, offered: &[u32]) -> Result<(), NegotiationError> {
    if offered.contains(&wanted.code()) {
        return Ok(());
    }
    Err(NegotiationError::NotOffered { wanted, offered: offered.iter().map(|&c| code_name(c)).collect() })
}

/// The layout of the frames the driver agreed to, or why it is not what `asked` says.
pub fn check_negotiated(asked: &V4l2Config, got: DriverFormat) -> Result<CaptureLayout, NegotiationError> {
    let fourcc = asked.fourcc;
    if got.code != fourcc.code() {
        return Err(NegotiationError::OtherFormat { wanted: fourcc, got: code_name(got.code) });
    }
    if (got.width, got.height) != (asked.width, asked.height) {
        return Err(NegotiationError::OtherSize {
            fourcc,
            wanted_width: asked.width,
            wanted_height: asked.height,
            got_width: got.width,
            got_height: got.height,
        });
    }
    let (w, h) = (got.width as usize, got.height as usize);
    let size = got.size_image as usize;
    let (stride, need) = match fourcc {
        Fourcc::Mjpeg => {
            return Ok(CaptureLayout { fourcc, width: got.width, height: got.height, stride: 0, frame_bytes: size })
        }
        Fourcc::Yuyv => {
            let stride = if got.bytes_per_line == 0 { w * 2 } else { got.bytes_per_line as usize };
            if stride < w * 2 {
                return Err(NegotiationError::ShortRows { fourcc, width: got.width, stride, min: w * 2 });
            }
            (stride, stride * h)
        }
        Fourcc::Nv12 => {
            let stride = if got.bytes_per_line == 0 { w } else { got.bytes_per_line as usize };
            if stride < w {
                return Err(NegotiationError::ShortRows { fourcc, width: got.width, stride, min: w });
            }
            (stride, stride * h + stride * (h / 2))
        }
    };
    // A driver that leaves the buffer size at 0 means "as the format needs".
    let frame_bytes = if size == 0 { need } else { size };
    if frame_bytes < need {
        return Err(NegotiationError::ShortBuffer { fourcc, size: frame_bytes, need });
    }
    Ok(CaptureLayout { fourcc, width: got.width, height: got.height, stride, frame_bytes: need })
}

/// Frames a second of a V4L2 frame interval (`numerator / denominator` seconds a frame).
pub fn fps_of_interval(numerator: u32, denominator: u32) -> Option<f64> {
    (numerator > 0).then(|| f64::from(denominator) / f64::from(numerator))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asked(fourcc: Fourcc) -> V4l2Config {
        V4l2Config { fourcc, width: 640, height: 480, ..V4l2Config::default() }
    }

    fn answer(fourcc: Fourcc, bytes_per_line: u32, size_image: u32) -> DriverFormat {
        DriverFormat { width: 640, height: 480, code: fourcc.code(), bytes_per_line, size_image }
    }

    #[test]
    fn the_format_must_be_offered() {
        let offered = [Fourcc::Mjpeg.code(), u32::from_le_bytes(*b"H264")];
        check_offered(Fourcc::Mjpeg, &offered).unwrap();
        let e = check_offered(Fourcc::Yuyv, &offered).unwrap_err();
        assert_eq!(e.to_string(), "the camera does not offer YUYV (it offers: MJPG, H264)");
    }

    #[test]
    fn raw_layouts_follow_the_drivers_pitch() {
        let l = check_negotiated(&asked(Fourcc::Yuyv), answer(Fourcc::Yuyv, 1280, 614_400)).unwrap();
        assert_eq!((l.stride, l.frame_bytes), (1280, 614_400));
        // Padded rows (some drivers align the pitch), a buffer rounded up to whole pages.
        let l = check_negotiated(&asked(Fourcc::Yuyv), answer(Fourcc::Yuyv, 1344, 647_168)).unwrap();
        assert_eq!((l.stride, l.frame_bytes), (1344, 645_120));
        let l = check_negotiated(&asked(Fourcc::Nv12), answer(Fourcc::Nv12, 0, 0)).unwrap();
        assert_eq!((l.stride, l.frame_bytes), (640, 460_800));
        let l = check_negotiated(&asked(Fourcc::Mjpeg), answer(Fourcc::Mjpeg, 0, 300_000)).unwrap();
        assert_eq!((l.stride, l.frame_bytes), (0, 300_000));
    }

    #[test]
    fn substitutions_by_the_driver_are_refused() {
        let e = check_negotiated(&asked(Fourcc::Nv12), answer(Fourcc::Yuyv, 1280, 614_400)).unwrap_err();
        assert_eq!(e.to_string(), "asked for NV12, the driver chose YUYV");
        let mut nearest = answer(Fourcc::Yuyv, 1280, 614_400);
        nearest.width = 320;
        nearest.height = 240;
        let e = check_negotiated(&asked(Fourcc::Yuyv), nearest).unwrap_err();
        assert_eq!(e.to_string(), "asked for 640×480 YUYV, the camera delivers 320×240");
        let e = check_negotiated(&asked(Fourcc::Yuyv), answer(Fourcc::Yuyv, 1000, 614_400)).unwrap_err();
        assert!(matches!(e, NegotiationError::ShortRows { stride: 1000, min: 1280, .. }), "{e}");
        let e = check_negotiated(&asked(Fourcc::Nv12), answer(Fourcc::Nv12, 640, 307_200)).unwrap_err();
        assert!(matches!(e, NegotiationError::ShortBuffer { need: 460_800, .. }), "{e}");
    }

    #[test]
    fn frame_intervals_as_rates() {
        assert_eq!(fps_of_interval(1, 30), Some(30.0));
        assert_eq!(fps_of_interval(1001, 30_000).map(|f| (f * 1000.0).round()), Some(29_970.0));
        assert_eq!(fps_of_interval(0, 30), None);
    }
}
