//! Headers that travel in front of shared-memory payloads (iceoryx2 user headers).
//!
//! All are `#[repr(C)]` with fixed-width fields and explicit padding, so a peer in another
//! language (iceoryx2's Python bindings, a vendor SDK in C) lays them out the same way. The
//! iceoryx2 type names are the constants [`ImageHeader::TYPE_NAME`],
//! [`GridHeader::TYPE_NAME`] and [`CloudHeader::TYPE_NAME`]; a foreign peer must register the
//! same names.

use crate::geometry::CellBox;

/// Pixel layouts a camera may publish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PixelFormat {
    /// 8-bit RGB, 3 bytes a pixel.
    Rgb8 = 1,
    /// 8-bit BGR, 3 bytes a pixel (OpenCV's order).
    Bgr8 = 2,
    /// 8-bit grey.
    Mono8 = 3,
}

impl PixelFormat {
    /// Bytes per pixel.
    pub const fn bytes_per_pixel(self) -> u32 {
        match self {
            PixelFormat::Rgb8 | PixelFormat::Bgr8 => 3,
            PixelFormat::Mono8 => 1,
        }
    }

    /// The format of a raw code, if known.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(PixelFormat::Rgb8),
            2 => Some(PixelFormat::Bgr8),
            3 => Some(PixelFormat::Mono8),
            _ => None,
        }
    }
}

/// The header in front of one camera frame's pixel bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(C)]
pub struct ImageHeader {
    /// Increases by one per frame of a camera.
    pub frame_id: u64,
    /// Capture time, nanoseconds of the host's monotonic clock (CLOCK_MONOTONIC).
    pub capture_time_ns: u64,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Bytes per row (≥ width × bytes per pixel).
    pub stride: u32,
    /// A [`PixelFormat`] code.
    pub pixel_format: u32,
}

impl ImageHeader {
    /// The iceoryx2 type name of this header.
    pub const TYPE_NAME: &'static str = "glide::ImageHeader";

    /// Payload bytes this header describes.
    pub const fn payload_len(&self) -> usize {
        self.stride as usize * self.height as usize
    }

    /// Check that the header is self-consistent and matches a payload of `len` bytes.
    pub fn validate(&self, len: usize) -> Result<PixelFormat, HeaderError> {
        let format =
            PixelFormat::from_code(self.pixel_format).ok_or(HeaderError::UnknownPixelFormat(self.pixel_format))?;
        let min_stride = u64::from(self.width) * u64::from(format.bytes_per_pixel());
        if u64::from(self.stride) < min_stride {
            return Err(HeaderError::StrideTooSmall { stride: self.stride, min: min_stride });
        }
        if self.payload_len() != len {
            return Err(HeaderError::LengthMismatch { expected: self.payload_len(), actual: len });
        }
        Ok(format)
    }
}

/// The header in front of one occupancy-grid window's cell bytes
/// (see [`crate::grid::CellState`] for the byte values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct GridHeader {
    /// ENU east of the window's south-west corner, metres.
    pub origin_x_m: f64,
    /// ENU north of the window's south-west corner, metres.
    pub origin_y_m: f64,
    /// Cell edge, metres.
    pub resolution_m: f64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Increases with every published change.
    pub seq: u64,
    /// The cells changed since the previous sequence number, in window coordinates.
    pub changed: CellBox,
}

impl GridHeader {
    /// The iceoryx2 type name of this header.
    pub const TYPE_NAME: &'static str = "glide::GridHeader";

    /// The grid geometry this header describes.
    pub fn geometry(&self) -> crate::grid::GridGeometry {
        crate::grid::GridGeometry {
            origin: crate::geometry::Point2::new(self.origin_x_m, self.origin_y_m),
            resolution_m: self.resolution_m,
            width: self.width,
            height: self.height,
        }
    }

    /// Check that the header matches a payload of `len` cells.
    pub fn validate(&self, len: usize) -> Result<(), HeaderError> {
        if !(self.resolution_m.is_finite() && self.resolution_m > 0.0) {
            return Err(HeaderError::BadResolution);
        }
        let expected = self.width as usize * self.height as usize;
        if expected != len {
            return Err(HeaderError::LengthMismatch { expected, actual: len });
        }
        Ok(())
    }
}

/// The header in front of one LiDAR revolution's points, each a [`CloudPoint`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(C)]
pub struct CloudHeader {
    /// Increases by one per revolution published.
    pub seq: u64,
    /// The revolution's first firing, nanoseconds of the host's monotonic clock
    /// (CLOCK_MONOTONIC).
    pub start_time_ns: u64,
    /// Its last firing, same clock.
    pub end_time_ns: u64,
    /// Points in the payload.
    pub points: u32,
    /// Bytes per point: `size_of::<CloudPoint>()` (16).
    pub point_stride: u32,
}

impl CloudHeader {
    /// The iceoryx2 type name of this header.
    pub const TYPE_NAME: &'static str = "glide::CloudHeader";

    /// Check that the header matches a payload of `len` bytes.
    pub fn validate(&self, len: usize) -> Result<(), HeaderError> {
        if self.point_stride as usize != std::mem::size_of::<CloudPoint>() {
            return Err(HeaderError::BadPointStride(self.point_stride));
        }
        let expected = self.points as usize * self.point_stride as usize;
        if expected != len {
            return Err(HeaderError::LengthMismatch { expected, actual: len });
        }
        Ok(())
    }
}

/// One return of a point cloud, motion-compensated into the fleet's ENU frame: 16 bytes,
/// four little-endian `f32` on the hosts GLIDE runs on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct CloudPoint {
    /// East of the fleet datum, metres.
    pub x_m: f32,
    /// North of the fleet datum, metres.
    pub y_m: f32,
    /// Above the vehicle's ground plane, metres.
    pub z_m: f32,
    /// When it was fired, microseconds after the header's `start_time_ns`.
    pub dt_us: f32,
}

impl CloudPoint {
    /// Its bytes as they travel.
    pub fn to_bytes(self) -> [u8; 16] {
        let mut b = [0u8; 16];
        for (i, v) in [self.x_m, self.y_m, self.z_m, self.dt_us].into_iter().enumerate() {
            b[i * 4..i * 4 + 4].copy_from_slice(&v.to_ne_bytes());
        }
        b
    }

    /// The point in `bytes` (16 of them).
    pub fn from_bytes(bytes: &[u8; 16]) -> Self {
        let f = |i: usize| f32::from_ne_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        Self { x_m: f(0), y_m: f(4), z_m: f(8), dt_us: f(12) }
    }
}

// With the `iceoryx2` feature the headers travel as iceoryx2 user headers. Safety: all are
// `repr(C)`, hold only plain integers and floats (no pointers, no heap), and their type names
// are the fixed constants a foreign publisher registers.
#[cfg(feature = "iceoryx2")]
// SAFETY: see above; the layout is pinned by the `layouts_are_fixed` test.
unsafe impl iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend for ImageHeader {
    unsafe fn type_name() -> &'static str {
        Self::TYPE_NAME
    }
}

#[cfg(feature = "iceoryx2")]
// SAFETY: see above; `CellBox` is `repr(C)` with four `u32`.
unsafe impl iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend for GridHeader {
    unsafe fn type_name() -> &'static str {
        Self::TYPE_NAME
    }
}

#[cfg(feature = "iceoryx2")]
// SAFETY: see above; five plain integers.
unsafe impl iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend for CloudHeader {
    unsafe fn type_name() -> &'static str {
        Self::TYPE_NAME
    }
}

/// Why a shared-memory header does not describe its payload.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HeaderError {
    /// The pixel format code is not one of [`PixelFormat`]'s.
    #[error("unknown pixel format code {0}")]
    UnknownPixelFormat(u32),
    /// Rows are shorter than the pixels they hold.
    #[error("stride {stride} is below width x bytes per pixel ({min})")]
    StrideTooSmall {
        /// The stride given.
        stride: u32,
        /// The least stride that fits a row.
        min: u64,
    },
    /// The payload is not the size the header says.
    #[error("payload holds {actual} bytes, header describes {expected}")]
    LengthMismatch {
        /// What the header describes.
        expected: usize,
        /// What arrived.
        actual: usize,
    },
    /// The grid resolution is not a positive finite number.
    #[error("grid resolution must be positive and finite")]
    BadResolution,
    /// A point cloud's points are not [`CloudPoint`]s.
    #[error("point stride {0} is not the 16 bytes of a CloudPoint")]
    BadPointStride(u32),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_fixed() {
        assert_eq!(std::mem::size_of::<ImageHeader>(), 32);
        assert_eq!(std::mem::size_of::<GridHeader>(), 56);
        assert_eq!(std::mem::size_of::<CloudHeader>(), 32);
        assert_eq!(std::mem::size_of::<CloudPoint>(), 16);
    }

    #[test]
    fn cloud_header_validation() {
        let h = CloudHeader { seq: 1, start_time_ns: 5, end_time_ns: 9, points: 3, point_stride: 16 };
        assert_eq!(h.validate(48), Ok(()));
        assert_eq!(h.validate(47), Err(HeaderError::LengthMismatch { expected: 48, actual: 47 }));
        assert_eq!(CloudHeader { point_stride: 12, ..h }.validate(36), Err(HeaderError::BadPointStride(12)));
        let p = CloudPoint { x_m: 1.5, y_m: -2.25, z_m: 0.5, dt_us: 99_000.0 };
        assert_eq!(CloudPoint::from_bytes(&p.to_bytes()), p);
    }

    #[test]
    fn image_header_validation() {
        let h =
            ImageHeader { frame_id: 1, capture_time_ns: 2, width: 1920, height: 1080, stride: 5760, pixel_format: 1 };
        assert_eq!(h.validate(5760 * 1080), Ok(PixelFormat::Rgb8));
        assert!(matches!(h.validate(10), Err(HeaderError::LengthMismatch { .. })));
        let bad = ImageHeader { stride: 100, ..h };
        assert!(matches!(bad.validate(100 * 1080), Err(HeaderError::StrideTooSmall { .. })));
        let fmt = ImageHeader { pixel_format: 9, ..h };
        assert_eq!(fmt.validate(5760 * 1080), Err(HeaderError::UnknownPixelFormat(9)));
    }
}
