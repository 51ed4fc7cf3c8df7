//! One PNG or JPEG file's bytes → RGB8 rows, through the `image` crate's decoders.

use std::io::Cursor;

use image::{ColorType, ImageDecoder, ImageReader};

/// Why one image file cannot be shown.
#[derive(Debug, thiserror::Error)]
pub enum ImageFileError {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// The bytes are not a PNG or JPEG the decoder takes.
    #[error("cannot decode: {0}")]
    Decode(String),
    /// The pixels come in a layout this source does not convert.
    #[error("unsupported pixel layout {0}")]
    Unsupported(String),
    /// The image has no pixels.
    #[error("empty image ({width}×{height})")]
    Empty {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The image is larger than a camera frame may be.
    #[error("{width}×{height} takes {need} bytes as RGB8, more than the {max} of a camera frame")]
    TooLarge {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes as RGB8.
        need: u64,
        /// The camera service's largest frame, bytes.
        max: usize,
    },
    /// The destination cannot hold the image.
    #[error("the destination holds {len} bytes with rows of {stride}; the image needs {need}")]
    Destination {
        /// Bytes given.
        len: usize,
        /// Bytes per row given.
        stride: usize,
        /// Bytes needed.
        need: usize,
    },
}

fn decoder(bytes: &[u8]) -> Result<impl ImageDecoder + '_, ImageFileError> {
    ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()?
        .into_decoder()
        .map_err(|e| ImageFileError::Decode(e.to_string()))
}

/// The size of the image in `bytes` (its header only), checked to fit `max_bytes` as RGB8.
pub fn probe(bytes: &[u8], max_bytes: usize) -> Result<(u32, u32), ImageFileError> {
    let (width, height) = decoder(bytes)?.dimensions();
    if width == 0 || height == 0 {
        return Err(ImageFileError::Empty { width, height });
    }
    let need = u64::from(width) * u64::from(height) * 3;
    if need > max_bytes as u64 {
        return Err(ImageFileError::TooLarge { width, height, need, max: max_bytes });
    }
    Ok((width, height))
}

/// Decode the image in `bytes` into RGB8 rows of `stride` bytes in `dst`: straight into it
/// when the file is 8-bit RGB and the rows are packed, else through `scratch` (kept by the
/// caller between frames). Grey becomes R = G = B, alpha is dropped (not blended), 16-bit
/// samples are scaled to 8 bits; pixels are taken as stored (EXIF orientation is not applied).
pub fn decode_rgb8(bytes: &[u8], dst: &mut [u8], stride: usize, scratch: &mut Vec<u8>) -> Result<(), ImageFileError> {
    let d = decoder(bytes)?;
    let (width, height) = d.dimensions();
    let row = width as usize * 3;
    let need = if height == 0 { 0 } else { stride.saturating_mul(height as usize - 1).saturating_add(row) };
    if stride < row || dst.len() < need {
        return Err(ImageFileError::Destination { len: dst.len(), stride, need });
    }
    let colour = d.color_type();
    let decode_err = |e: image::ImageError| ImageFileError::Decode(e.to_string());
    if colour == ColorType::Rgb8 && stride == row {
        return d.read_image(&mut dst[..row * height as usize]).map_err(decode_err);
    }
    let channels = usize::from(colour.channel_count());
    let sample_bytes = usize::from(colour.bytes_per_pixel()) / channels.max(1);
    if !matches!(colour, ColorType::L8 | ColorType::La8 | ColorType::Rgb8 | ColorType::Rgba8)
        && !matches!(colour, ColorType::L16 | ColorType::La16 | ColorType::Rgb16 | ColorType::Rgba16)
    {
        return Err(ImageFileError::Unsupported(format!("{colour:?}")));
    }
    let total = usize::try_from(d.total_bytes()).map_err(|_| ImageFileError::Unsupported(format!("{colour:?}")))?;
    scratch.resize(total, 0);
    d.read_image(scratch).map_err(decode_err)?;
    let pixel = channels * sample_bytes;
    let sample = |p: &[u8], c: usize| -> u8 {
        if sample_bytes == 1 {
            p[c]
        } else {
            let v = u32::from(u16::from_ne_bytes([p[2 * c], p[2 * c + 1]]));
            ((v * 255 + 32_767) / 65_535) as u8
        }
    };
    for (s, d) in scratch.chunks_exact(pixel * width as usize).zip(dst.chunks_mut(stride)) {
        for (p, out) in s.chunks_exact(pixel).zip(d[..row].chunks_exact_mut(3)) {
            if channels >= 3 {
                out.copy_from_slice(&[sample(p, 0), sample(p, 1), sample(p, 2)]);
            } else {
                out.fill(sample(p, 0));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32, colour: image::ExtendedColorType, pixels: &[u8]) -> Vec<u8> {
        use image::ImageEncoder;
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out).write_image(pixels, width, height, colour).unwrap();
        out
    }

    #[test]
    fn rgb_png_goes_straight_in_other_layouts_through_scratch() {
        let rgb: Vec<u8> = (0..4 * 3 * 3).map(|i| i as u8 * 7).collect();
        let file = png(4, 3, image::ExtendedColorType::Rgb8, &rgb);
        assert_eq!(probe(&file, 36).unwrap(), (4, 3));
        let mut scratch = Vec::new();
        let mut dst = vec![0u8; 36];
        decode_rgb8(&file, &mut dst, 12, &mut scratch).unwrap();
        assert_eq!(dst, rgb);
        assert!(scratch.is_empty(), "packed RGB8 decodes without the scratch buffer");
        // Padded rows.
        let mut dst = vec![1u8; 14 * 3];
        decode_rgb8(&file, &mut dst, 14, &mut scratch).unwrap();
        for r in 0..3 {
            assert_eq!(&dst[r * 14..r * 14 + 12], &rgb[r * 12..r * 12 + 12]);
            assert_eq!(&dst[r * 14 + 12..r * 14 + 14], &[1, 1]);
        }
    }

    #[test]
    fn grey_alpha_and_sixteen_bit_become_rgb8() {
        let mut scratch = Vec::new();
        let mut dst = vec![0u8; 6];
        let grey = png(2, 1, image::ExtendedColorType::L8, &[10, 250]);
        decode_rgb8(&grey, &mut dst, 6, &mut scratch).unwrap();
        assert_eq!(dst, [10, 10, 10, 250, 250, 250]);
        let rgba = png(2, 1, image::ExtendedColorType::Rgba8, &[1, 2, 3, 0, 4, 5, 6, 255]);
        decode_rgb8(&rgba, &mut dst, 6, &mut scratch).unwrap();
        assert_eq!(dst, [1, 2, 3, 4, 5, 6]);
        // The encoder takes 16-bit samples in native byte order.
        let samples: Vec<u8> = [65_535u16, 32_768, 127].iter().flat_map(|v| v.to_ne_bytes()).collect();
        let deep = png(1, 1, image::ExtendedColorType::Rgb16, &samples);
        decode_rgb8(&deep, &mut dst[..3], 3, &mut scratch).unwrap();
        assert_eq!(&dst[..3], &[255, 128, 0]);
    }

    #[test]
    fn bad_files_and_sizes_are_typed_errors() {
        assert!(matches!(probe(b"not an image", 100), Err(ImageFileError::Decode(_))));
        let file = png(4, 3, image::ExtendedColorType::Rgb8, &[0; 36]);
        assert!(matches!(probe(&file[..20], 100), Err(ImageFileError::Decode(_))));
        assert!(matches!(probe(&file, 35), Err(ImageFileError::TooLarge { need: 36, max: 35, .. })));
        let mut dst = vec![0u8; 35];
        assert!(matches!(
            decode_rgb8(&file, &mut dst, 12, &mut Vec::new()),
            Err(ImageFileError::Destination { need: 36, .. })
        ));
        let mut dst = vec![0u8; 36];
        let cut = &file[..file.len() - 20];
        assert!(matches!(decode_rgb8(cut, &mut dst, 12, &mut Vec::new()), Err(ImageFileError::Decode(_))));
    }
}
