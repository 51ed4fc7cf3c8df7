//! `glide ablation`'s pictures: each written as SVG and rasterised beside it as PNG.

use std::path::{Path, PathBuf};

use glide_sim::figures::tracks;
use glide_sim::{Setting, SimConfig, World};

use super::sim::write_file;

/// Why a picture could not be written.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FigureError {
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Rasterising failed.
    #[error("cannot draw {path}: {source}")]
    Png {
        /// The file.
        path: PathBuf,
        /// Why.
        source: crate::png::PngError,
    },
}

/// Write `svg` to `dir/stem.svg` and its raster to `dir/stem.png`; returns both paths.
pub(crate) fn write_svg_and_png(dir: &Path, stem: &str, svg: &str) -> Result<[PathBuf; 2], FigureError> {
    let (svg_path, png_path) = (dir.join(format!("{stem}.svg")), dir.join(format!("{stem}.png")));
    write_file(&svg_path, svg.as_bytes()).map_err(|source| FigureError::Write { path: svg_path.clone(), source })?;
    let png = crate::png::svg_to_png(svg, 1.5).map_err(|source| FigureError::Png { path: png_path.clone(), source })?;
    write_file(&png_path, &png).map_err(|source| FigureError::Write { path: png_path.clone(), source })?;
    Ok([svg_path, png_path])
}

/// GT, Local and GLIDE on `world` from one start (`cfg`'s seed and start jitter, λ 1), drawn
/// to `dir/trajectories-<world name>.{svg,png}`.
pub(crate) fn write_trajectories(dir: &Path, world: &World, cfg: &SimConfig) -> Result<[PathBuf; 2], FigureError> {
    let cfg = SimConfig { lambda: 1.0, ..cfg.clone() };
    let runs = tracks::run_settings(world, &cfg, &[Setting::Gt, Setting::Local, Setting::Glide]);
    let title = format!(
        "{}: GT Map, Local and GLIDE from one start | λ 1 | seed {} | {:?} perception",
        world.name, cfg.seed, cfg.perception
    );
    let stem: String =
        world.name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    write_svg_and_png(dir, &format!("trajectories-{stem}"), &tracks::render(world, &title, &runs))
}
