//! The PNG twin of `glide sim`'s SVG picture, rasterised in pure Rust (resvg): no system
//! package is needed. Labels are drawn with a system sans-serif font when one is installed;
//! without fonts the picture is complete but unlabelled (and says so in the log).

use resvg::{tiny_skia, usvg};

/// Why the PNG could not be made.
#[derive(Debug, thiserror::Error)]
pub(crate) enum PngError {
    /// Our own SVG did not parse (a bug in the picture).
    #[error("the picture's SVG does not parse: {0}")]
    Parse(#[from] usvg::Error),
    /// The picture has no area.
    #[error("the picture is empty ({0} x {1} px)")]
    Empty(u32, u32),
    /// PNG encoding failed.
    #[error("encoding the PNG: {0}")]
    Encode(String),
}

/// Common sans-serif families, in order of preference, else any installed family.
fn sans_serif(fonts: &usvg::fontdb::Database) -> Option<String> {
    let installed: Vec<&str> = fonts.faces().flat_map(|f| f.families.iter().map(|(name, _)| name.as_str())).collect();
    ["DejaVu Sans", "Liberation Sans", "Noto Sans", "Arial", "Helvetica", "FreeSans"]
        .into_iter()
        .find(|want| installed.contains(want))
        .or(installed.first().copied())
        .map(str::to_owned)
}

fn options() -> usvg::Options<'static> {
    let mut options = usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_system_fonts();
    match sans_serif(fonts) {
        Some(family) => fonts.set_sans_serif_family(family),
        None => tracing::warn!("no system font: the PNG picture has no labels (the SVG has them)"),
    }
    options
}

/// Rasterise `svg` at `scale` (1.0: one pixel per SVG unit) into PNG bytes.
pub(crate) fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PngError> {
    let tree = usvg::Tree::from_str(svg, &options())?;
    let size = tree.size().to_int_size().scale_by(scale).ok_or(PngError::Empty(0, 0))?;
    let mut pixmap =
        tiny_skia::Pixmap::new(size.width(), size.height()).ok_or(PngError::Empty(size.width(), size.height()))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PngError::Encode(e.to_string()))
}

/// Draw `svg` (its units: pixels of the image) over a `width x height` RGB8 image, as PNG bytes.
pub(crate) fn overlay_png(rgb: &[u8], width: u32, height: u32, svg: &str) -> Result<Vec<u8>, PngError> {
    let tree = usvg::Tree::from_str(svg, &options())?;
    let mut pixmap = tiny_skia::Pixmap::new(width, height).ok_or(PngError::Empty(width, height))?;
    for (dst, src) in pixmap.data_mut().chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
        dst.copy_from_slice(&[src[0], src[1], src[2], 255]);
    }
    resvg::render(&tree, tiny_skia::Transform::identity(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PngError::Encode(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_becomes_a_png_of_its_size_with_its_colours() {
        let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="40" height="20" viewBox="0 0 40 20"><rect x="0" y="0" width="20" height="20" fill="#ff0000"/></svg>"##;
        let png = svg_to_png(svg, 2.0).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let img = tiny_skia::Pixmap::decode_png(&png).unwrap();
        assert_eq!((img.width(), img.height()), (80, 40));
        let left = img.pixel(10, 10).unwrap();
        let right = img.pixel(70, 10).unwrap();
        assert_eq!((left.red(), left.green(), left.blue()), (255, 0, 0), "the red square");
        assert_eq!((right.red(), right.green(), right.blue()), (255, 255, 255), "the white background");
    }

    #[test]
    fn a_broken_svg_is_an_error_not_a_panic() {
        assert!(matches!(svg_to_png("<svg", 1.0), Err(PngError::Parse(_))));
    }
}
