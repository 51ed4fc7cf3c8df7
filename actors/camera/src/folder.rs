//! Replaying a folder of images as a camera: the PNG and JPEG files of a directory in name
//! order, once or looping, each decoded to RGB8 into the caller's destination.
//!
//! - [`list_images`]: which files, in which order.
//! - [`Pacer`]: when the next frame is due, on a clock the caller reads (a step function).
//! - [`Playlist`]: which file is next, and when the replay is over.
//! - [`FolderReplay`]: the files read and decoded; an unreadable one is reported to the
//!   caller and skipped, a folder with nothing readable is an error.

mod decode;
mod pace;
mod playlist;

use std::io::Read;
use std::path::{Path, PathBuf};

pub use decode::{decode_rgb8, probe, ImageFileError};
pub use pace::{Pace, Pacer};
pub use playlist::{Playlist, Step};

/// File name extensions of the images a folder replay shows (any case).
pub const EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// Why a folder cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The folder cannot be listed.
    #[error("cannot list {dir}: {source}")]
    List {
        /// The folder.
        dir: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The folder holds no image file.
    #[error("{dir} holds no PNG or JPEG file (*.png, *.jpg, *.jpeg)")]
    Empty {
        /// The folder.
        dir: PathBuf,
    },
    /// A whole pass over the folder found no image it could show.
    #[error("none of the {count} image files in {dir} can be shown")]
    NothingReadable {
        /// The folder.
        dir: PathBuf,
        /// Files in it.
        count: usize,
    },
}

/// The image files of `dir` (by extension, see [`EXTENSIONS`]; symbolic links followed),
/// sorted by file name.
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>, FolderError> {
    let list = |source| FolderError::List { dir: dir.to_owned(), source };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(list)? {
        let path = entry.map_err(list)?.path();
        let is_image = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| EXTENSIONS.iter().any(|x| e.eq_ignore_ascii_case(x)));
        if is_image && path.is_file() {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(FolderError::Empty { dir: dir.to_owned() });
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    Ok(files)
}

/// The image a replay announced: shown by [`FolderReplay::write_rgb8`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplayImage {
    /// Its index in [`FolderReplay::files`].
    pub index: usize,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// A folder's images, one after the other. Holds the current file's bytes and a decoding
/// buffer, both reused from frame to frame.
#[derive(Debug)]
pub struct FolderReplay {
    dir: PathBuf,
    files: Vec<PathBuf>,
    playlist: Playlist,
    max_bytes: usize,
    bytes: Vec<u8>,
    scratch: Vec<u8>,
    current: Option<ReplayImage>,
}

impl FolderReplay {
    /// The images of `dir`, once through or looping; an image that would take more than
    /// `max_bytes` as RGB8 is skipped.
    pub fn open(dir: &Path, looping: bool, max_bytes: usize) -> Result<Self, FolderError> {
        let files = list_images(dir)?;
        Ok(Self {
            dir: dir.to_owned(),
            playlist: Playlist::new(files.len(), looping),
            files,
            max_bytes,
            bytes: Vec::new(),
            scratch: Vec::new(),
            current: None,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The files, in the order they are shown.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Read the next file that can be shown and announce its size. Files that cannot be
    /// read or decoded, or are too large, go to `on_skip` and are passed over. `Ok(None)`:
    /// the replay is over (not looping).
    pub fn next_image(
        &mut self,
        on_skip: &mut dyn FnMut(&Path, &ImageFileError),
    ) -> Result<Option<ReplayImage>, FolderError> {
        self.current = None;
        loop {
            let index = match self.playlist.next_step() {
                Step::Show(i) => i,
                Step::End => return Ok(None),
                Step::NothingShown => {
                    return Err(FolderError::NothingReadable { dir: self.dir.clone(), count: self.files.len() })
                }
            };
            match self.load(index) {
                Ok((width, height)) => {
                    self.playlist.shown();
                    let image = ReplayImage { index, width, height };
                    self.current = Some(image);
                    return Ok(Some(image));
                }
                Err(e) => on_skip(&self.files[index], &e),
            }
        }
    }

    fn load(&mut self, index: usize) -> Result<(u32, u32), ImageFileError> {
        self.bytes.clear();
        std::fs::File::open(&self.files[index])?.read_to_end(&mut self.bytes)?;
        probe(&self.bytes, self.max_bytes)
    }

    /// Decode the announced image into RGB8 rows of `stride` bytes in `dst` (see
    /// [`decode_rgb8`]). A file whose data turns out to be broken past its header is an
    /// error here; the replay goes on with the next one.
    pub fn write_rgb8(&mut self, dst: &mut [u8], stride: usize) -> Result<ReplayImage, ImageFileError> {
        let image = self.current.take().ok_or(ImageFileError::Decode("no image announced".into()))?;
        decode_rgb8(&self.bytes, dst, stride, &mut self.scratch)?;
        Ok(image)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_png(path: &Path, width: u32, height: u32, value: u8) {
        image::RgbImage::from_pixel(width, height, image::Rgb([value, value / 2, 255 - value])).save(path).unwrap();
    }

    #[test]
    fn lists_images_by_name_and_ignores_the_rest() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["b.PNG", "a.jpg", "c.jpeg", "notes.txt", "z.png.bak"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        std::fs::create_dir(dir.path().join("d.png")).unwrap();
        let names: Vec<_> = list_images(dir.path())
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.jpg", "b.PNG", "c.jpeg"]);
    }

    #[test]
    fn an_empty_or_missing_folder_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("readme.txt"), b"x").unwrap();
        let e = FolderReplay::open(dir.path(), true, 1 << 20).unwrap_err();
        assert!(matches!(e, FolderError::Empty { .. }));
        assert!(e.to_string().contains("holds no PNG or JPEG file"), "{e}");
        let e = FolderReplay::open(&dir.path().join("absent"), true, 1 << 20).unwrap_err();
        assert!(matches!(e, FolderError::List { .. }), "{e}");
    }

    #[test]
    fn unreadable_files_are_skipped_and_counted() {
        let dir = tempfile::tempdir().unwrap();
        write_png(&dir.path().join("1.png"), 4, 2, 10);
        std::fs::write(dir.path().join("2.png"), b"garbage").unwrap();
        write_png(&dir.path().join("3.png"), 8, 8, 200);
        write_png(&dir.path().join("4.png"), 64, 64, 1);
        let mut replay = FolderReplay::open(dir.path(), false, 8 * 8 * 3).unwrap();
        let mut skipped = Vec::new();
        let mut shown = Vec::new();
        while let Some(image) =
            replay.next_image(&mut |p, e| skipped.push((p.file_name().unwrap().to_owned(), e.to_string()))).unwrap()
        {
            let mut dst = vec![0u8; (image.width * image.height * 3) as usize];
            replay.write_rgb8(&mut dst, image.width as usize * 3).unwrap();
            shown.push((image.index, image.width, dst[0]));
        }
        assert_eq!(shown, [(0, 4, 10), (2, 8, 200)]);
        assert_eq!(skipped.len(), 2, "{skipped:?}");
        assert!(skipped[0].1.starts_with("cannot decode"), "{skipped:?}");
        assert!(skipped[1].1.contains("more than the 192 of a camera frame"), "{skipped:?}");
    }

    #[test]
    fn a_looping_replay_of_nothing_readable_stops_with_an_error() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.jpg"), b"garbage").unwrap();
        let mut replay = FolderReplay::open(dir.path(), true, 1 << 20).unwrap();
        let mut skips = 0;
        let e = replay.next_image(&mut |_, _| skips += 1).unwrap_err();
        assert!(matches!(e, FolderError::NothingReadable { count: 1, .. }), "{e}");
        assert_eq!(skips, 1);
    }

    #[test]
    fn writing_needs_an_announced_image() {
        let dir = tempfile::tempdir().unwrap();
        write_png(&dir.path().join("1.png"), 2, 2, 0);
        let mut replay = FolderReplay::open(dir.path(), true, 1 << 20).unwrap();
        assert!(replay.write_rgb8(&mut [0; 12], 6).is_err());
        replay.next_image(&mut |_, _| {}).unwrap().unwrap();
        replay.write_rgb8(&mut [0; 12], 6).unwrap();
        assert!(replay.write_rgb8(&mut [0; 12], 6).is_err(), "each image is written once");
    }
}
