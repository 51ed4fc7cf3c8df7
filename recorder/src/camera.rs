//! Camera frames as views: downsampled to a width, JPEG-encoded, as
//! `foxglove.CompressedImage`; and detection boxes as `foxglove.ImageAnnotations` on the
//! downsampled image.

use std::borrow::Cow;

use fast_image_resize::images::{Image, ImageRef};
use fast_image_resize::{FilterType as ResizeFilter, PixelType, ResizeAlg, ResizeOptions, Resizer};
use glide_messages::shm::{HeaderError, ImageHeader, PixelFormat};
use jpeg_encoder::{ColorType, Encoder};

use crate::foxglove::{self as fg, CompressedImage, ImageAnnotations};

/// The JPEG quality of camera views.
pub const JPEG_QUALITY: u8 = 80;

/// Why a frame could not be made into a view.
#[derive(Debug, thiserror::Error)]
pub enum CameraViewError {
    /// The frame's header does not describe its bytes.
    #[error("the frame's header: {0}")]
    Header(#[from] HeaderError),
    /// The frame has no pixels.
    #[error("the frame is empty ({0} x {1} px)")]
    Empty(u32, u32),
    /// Downsampling failed.
    #[error("downsampling: {0}")]
    Resize(String),
    /// JPEG encoding failed.
    #[error("encoding the JPEG: {0}")]
    Encode(String),
}

/// The scale from a `width`-pixel-wide frame to its view at most `max_width` wide (1 when
/// it is no wider).
pub fn view_scale(width: u32, max_width: u32) -> f64 {
    if width > max_width && width > 0 {
        f64::from(max_width.max(1)) / f64::from(width)
    } else {
        1.0
    }
}

/// The view of the frame `header` describes in `pixels`, at most `max_width` wide (the
/// aspect kept), as a JPEG stamped `timestamp` in `frame_id`.
pub fn camera_view(
    header: &ImageHeader,
    pixels: &[u8],
    max_width: u32,
    timestamp: fg::Time,
    frame_id: &str,
) -> Result<CompressedImage, CameraViewError> {
    let jpeg = jpeg_view(header, pixels, max_width)?;
    Ok(CompressedImage { timestamp, frame_id: frame_id.to_owned(), data: fg::base64(&jpeg), format: "jpeg".into() })
}

/// The frame `header` describes in `pixels`, at most `max_width` wide (the aspect kept), as
/// JPEG bytes. The frame is read in place (copied only when its rows are padded),
/// downsampled with a bilinear convolution and encoded, both with SIMD where the CPU has it.
pub fn jpeg_view(header: &ImageHeader, pixels: &[u8], max_width: u32) -> Result<Vec<u8>, CameraViewError> {
    let format = header.validate(pixels.len())?;
    let (w, h) = (header.width, header.height);
    if w == 0 || h == 0 {
        return Err(CameraViewError::Empty(w, h));
    }
    let bpp = format.bytes_per_pixel() as usize;
    let (row, stride) = (w as usize * bpp, header.stride as usize);
    let tight: Cow<'_, [u8]> = if stride == row {
        Cow::Borrowed(&pixels[..row * h as usize])
    } else {
        Cow::Owned(pixels.chunks(stride).take(h as usize).flat_map(|r| &r[..row]).copied().collect())
    };
    let (pixel_type, color) = match format {
        PixelFormat::Mono8 => (PixelType::U8, ColorType::Luma),
        PixelFormat::Rgb8 => (PixelType::U8x3, ColorType::Rgb),
        PixelFormat::Bgr8 => (PixelType::U8x3, ColorType::Bgr),
    };
    let scale = view_scale(w, max_width);
    let (vw, vh) = (((f64::from(w) * scale).round() as u32).max(1), ((f64::from(h) * scale).round() as u32).max(1));
    let view = if scale < 1.0 {
        let resize = |e: &dyn std::fmt::Display| CameraViewError::Resize(e.to_string());
        let src = ImageRef::new(w, h, &tight, pixel_type).map_err(|e| resize(&e))?;
        let mut dst = Image::new(vw, vh, pixel_type);
        let options = ResizeOptions::new().resize_alg(ResizeAlg::Convolution(ResizeFilter::Bilinear));
        Resizer::new().resize(&src, &mut dst, &options).map_err(|e| resize(&e))?;
        dst.into_vec()
    } else {
        tight.into_owned()
    };
    let too_large = || CameraViewError::Encode(format!("{vw} x {vh} px is larger than a JPEG can be"));
    let (jw, jh) = (u16::try_from(vw).map_err(|_| too_large())?, u16::try_from(vh).map_err(|_| too_large())?);
    let mut jpeg = Vec::new();
    Encoder::new(&mut jpeg, JPEG_QUALITY)
        .encode(&view, jw, jh, color)
        .map_err(|e| CameraViewError::Encode(e.to_string()))?;
    Ok(jpeg)
}

/// One detection box as the view draws it: pixels of the full frame `(x0, y0, x1, y1)`, a
/// label, and whether it is a victim (red) or an obstacle (amber).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewBox {
    /// Corners, pixels of the full frame.
    pub bbox: [f32; 4],
    /// The label drawn above it.
    pub label: String,
    /// A victim (red) or anything else (amber).
    pub victim: bool,
}

/// The boxes of a frame `frame_width` pixels wide, drawn on its view at most `max_width`
/// wide, stamped with the frame's capture time `timestamp`.
pub fn annotations(boxes: &[ViewBox], frame_width: u32, max_width: u32, timestamp: fg::Time) -> ImageAnnotations {
    let s = view_scale(frame_width, max_width);
    let mut a = ImageAnnotations::default();
    for b in boxes {
        let [x0, y0, x1, y1] = b.bbox.map(|v| f64::from(v) * s);
        let color = if b.victim {
            fg::Color { r: 0.95, g: 0.1, b: 0.1, a: 1.0 }
        } else {
            fg::Color { r: 1.0, g: 0.7, b: 0.0, a: 1.0 }
        };
        a.boxed(timestamp, (x0, y0, x1, y1), b.label.clone(), color);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, format: PixelFormat) -> (ImageHeader, Vec<u8>) {
        let bpp = format.bytes_per_pixel();
        let header = ImageHeader {
            frame_id: 1,
            capture_time_ns: 5,
            width: w,
            height: h,
            stride: w * bpp + 4,
            pixel_format: format as u32,
        };
        let bytes = (0..header.payload_len()).map(|i| (i % 251) as u8).collect();
        (header, bytes)
    }

    #[test]
    fn a_wide_frame_is_downsampled_to_the_views_width_as_a_jpeg() {
        for format in [PixelFormat::Rgb8, PixelFormat::Bgr8, PixelFormat::Mono8] {
            let (h, px) = frame(1280, 720, format);
            let jpeg = jpeg_view(&h, &px, 640).unwrap();
            let img = image::load_from_memory_with_format(&jpeg, image::ImageFormat::Jpeg).unwrap();
            assert_eq!((img.width(), img.height()), (640, 360), "{format:?}");
        }
        let (h, px) = frame(320, 200, PixelFormat::Rgb8);
        let view = camera_view(&h, &px, 640, fg::Time::from_ns(5), "camera").unwrap();
        assert_eq!((view.format.as_str(), view.data.len() % 4), ("jpeg", 0));
        let img = image::load_from_memory(&jpeg_view(&h, &px, 640).unwrap()).unwrap();
        assert_eq!((img.width(), img.height()), (320, 200), "a narrower frame is kept as it is");
    }

    #[test]
    fn a_bgr_frame_is_recorded_in_rgb() {
        let (mut h, _) = frame(1280, 720, PixelFormat::Bgr8);
        h.stride = 1280 * 3;
        let px: Vec<u8> = [200u8, 20, 10].repeat(1280 * 720);
        let img = image::load_from_memory(&jpeg_view(&h, &px, 640).unwrap()).unwrap().to_rgb8();
        let [r, g, b] = img.get_pixel(320, 180).0;
        assert!(r < 30 && g < 40 && b > 170, "blue stays blue: ({r}, {g}, {b})");
    }

    #[test]
    fn a_header_that_does_not_match_its_bytes_is_an_error() {
        let (h, px) = frame(64, 48, PixelFormat::Rgb8);
        assert!(matches!(camera_view(&h, &px[1..], 640, fg::Time::default(), "c"), Err(CameraViewError::Header(_))));
        let bad = ImageHeader { pixel_format: 99, ..h };
        assert!(matches!(camera_view(&bad, &px, 640, fg::Time::default(), "c"), Err(CameraViewError::Header(_))));
    }

    #[test]
    fn boxes_are_scaled_onto_the_view() {
        let b = ViewBox { bbox: [100.0, 50.0, 300.0, 250.0], label: "victim 0.9".into(), victim: true };
        let a = annotations(&[b], 1280, 640, fg::Time::from_ns(7));
        let xs: Vec<(f64, f64)> = a.points[0].points.iter().map(|p| (p.x, p.y)).collect();
        assert_eq!(xs, [(50.0, 25.0), (150.0, 25.0), (150.0, 125.0), (50.0, 125.0)]);
        assert_eq!(a.texts[0].text, "victim 0.9");
    }
}
