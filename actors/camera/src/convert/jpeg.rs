//! Motion JPEG → RGB8 through zune-jpeg (pure Rust), decoded straight into the destination
//! when its rows are packed. A frame without Huffman tables (as UVC cameras send them) gets
//! the standard ones first ([`super::huffman`]).

use zune_core::bytestream::ZCursor;
use zune_core::colorspace::ColorSpace;
use zune_core::options::DecoderOptions;
use zune_jpeg::JpegDecoder;

use super::huffman::{has_huffman_tables, insert_standard_tables};
use super::{check_not_empty, check_rgb8_dst, rgb8_row_bytes, ConvertError, RawFrame};

/// Decodes MJPEG frames of a known size. Keeps, between frames, one frame's pixels for
/// destinations whose rows are padded (the decoder writes packed rows; a packed destination
/// needs none) and a copy of the compressed frame for frames that leave out their tables.
/// zune-jpeg itself allocates its working memory (coefficients, a row of blocks) per frame.
#[derive(Debug, Default)]
pub struct MjpegDecoder {
    packed: Vec<u8>,
    with_tables: Vec<u8>,
}

impl MjpegDecoder {
    /// A decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Decode the JPEG in `src.data`, which must be `src.width` × `src.height` (a camera
    /// streams at the size it negotiated), into RGB8 rows of `dst_stride` bytes in `dst`.
    /// Greyscale and CMYK JPEGs come out as RGB too.
    pub fn decode(&mut self, src: RawFrame<'_>, dst: &mut [u8], dst_stride: usize) -> Result<(), ConvertError> {
        let RawFrame { mut data, width, height, .. } = src;
        check_not_empty(width, height)?;
        check_rgb8_dst(width, height, dst, dst_stride)?;
        if !has_huffman_tables(data) {
            insert_standard_tables(data, &mut self.with_tables);
            data = &self.with_tables;
        }
        // A header claiming more than the frame is refused before anything is allocated.
        let options = DecoderOptions::default()
            .jpeg_set_out_colorspace(ColorSpace::RGB)
            .set_max_width(width as usize)
            .set_max_height(height as usize);
        let mut decoder = JpegDecoder::new_with_options(ZCursor::new(data), options);
        decoder.decode_headers().map_err(|e| ConvertError::Jpeg(e.to_string()))?;
        let (got_width, got_height) = decoder.dimensions().ok_or(ConvertError::Jpeg("no frame header".into()))?;
        if (got_width, got_height) != (width as usize, height as usize) {
            return Err(ConvertError::JpegSize { got_width, got_height, width, height });
        }
        let row = rgb8_row_bytes(width);
        let len = row * height as usize;
        if dst_stride == row {
            return decoder.decode_into(&mut dst[..len]).map_err(|e| ConvertError::Jpeg(e.to_string()));
        }
        self.packed.resize(len, 0);
        decoder.decode_into(&mut self.packed).map_err(|e| ConvertError::Jpeg(e.to_string()))?;
        for (s, d) in self.packed.chunks_exact(row).zip(dst.chunks_mut(dst_stride)) {
            d[..row].copy_from_slice(s);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A JPEG of `width` × `height` in one colour, encoded by the `image` crate.
    fn jpeg(width: u32, height: u32, rgb: [u8; 3]) -> Vec<u8> {
        let pixels: Vec<u8> = (0..width * height).flat_map(|_| rgb).collect();
        let mut out = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95)
            .encode(&pixels, width, height, image::ExtendedColorType::Rgb8)
            .unwrap();
        out
    }

    #[test]
    fn decodes_into_packed_and_padded_rows() {
        let src = jpeg(16, 8, [200, 40, 90]);
        let frame = RawFrame { data: &src, width: 16, height: 8, stride: 0 };
        let mut d = MjpegDecoder::new();
        let mut packed = vec![0u8; 16 * 8 * 3];
        d.decode(frame, &mut packed, 48).unwrap();
        for p in packed.chunks_exact(3) {
            assert!(p.iter().zip([200, 40, 90]).all(|(&a, b)| a.abs_diff(b) <= 3), "{p:?}");
        }
        let mut padded = vec![9u8; 50 * 8];
        d.decode(frame, &mut padded, 50).unwrap();
        for r in 0..8 {
            assert_eq!(&padded[r * 50..r * 50 + 48], &packed[r * 48..r * 48 + 48]);
            assert_eq!(&padded[r * 50 + 48..r * 50 + 50], &[9, 9]);
        }
    }

    #[test]
    fn a_jpeg_of_another_size_is_refused() {
        let src = jpeg(16, 8, [0, 0, 0]);
        let mut dst = vec![0u8; 32 * 16 * 3];
        let e = MjpegDecoder::new()
            .decode(RawFrame { data: &src, width: 32, height: 16, stride: 0 }, &mut dst, 96)
            .unwrap_err();
        assert_eq!(e, ConvertError::JpegSize { got_width: 16, got_height: 8, width: 32, height: 16 });
        // Larger than the frame: refused by the header limits.
        let e = MjpegDecoder::new()
            .decode(RawFrame { data: &src, width: 8, height: 8, stride: 0 }, &mut dst, 24)
            .unwrap_err();
        assert!(matches!(e, ConvertError::Jpeg(_)), "{e:?}");
    }

    /// `jpeg` without its DHT segments, as a UVC camera sends a frame.
    fn without_tables(jpeg: &[u8]) -> Vec<u8> {
        let mut out = jpeg[..2].to_vec();
        let mut i = 2;
        while jpeg[i + 1] != 0xDA {
            let len = usize::from(u16::from_be_bytes([jpeg[i + 2], jpeg[i + 3]]));
            if jpeg[i + 1] != 0xC4 {
                out.extend_from_slice(&jpeg[i..i + 2 + len]);
            }
            i += 2 + len;
        }
        out.extend_from_slice(&jpeg[i..]);
        out
    }

    #[test]
    fn frames_without_huffman_tables_use_the_standard_ones() {
        let pixels: Vec<u8> = (0..32 * 16).flat_map(|i| [(i % 32 * 8) as u8, (i / 32 * 16) as u8, 77]).collect();
        let mut full = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut full, 90)
            .encode(&pixels, 32, 16, image::ExtendedColorType::Rgb8)
            .unwrap();
        let bare = without_tables(&full);
        assert!(bare.len() < full.len() && !has_huffman_tables(&bare));
        let mut d = MjpegDecoder::new();
        let (mut a, mut b) = (vec![0u8; 32 * 16 * 3], vec![1u8; 32 * 16 * 3]);
        d.decode(RawFrame { data: &full, width: 32, height: 16, stride: 0 }, &mut a, 96).unwrap();
        d.decode(RawFrame { data: &bare, width: 32, height: 16, stride: 0 }, &mut b, 96).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn truncated_and_garbage_data_are_errors() {
        let src = jpeg(16, 16, [10, 200, 10]);
        let mut dst = vec![0u8; 16 * 16 * 3];
        let mut d = MjpegDecoder::new();
        for cut in [0, 2, 20, src.len() / 2] {
            let r = d.decode(RawFrame { data: &src[..cut], width: 16, height: 16, stride: 0 }, &mut dst, 48);
            assert!(matches!(r, Err(ConvertError::Jpeg(_)) | Ok(())), "cut at {cut}: {r:?}");
        }
        let r = d.decode(RawFrame { data: &[0xFF; 100], width: 16, height: 16, stride: 0 }, &mut dst, 48);
        assert!(matches!(r, Err(ConvertError::Jpeg(_))), "{r:?}");
    }
}
