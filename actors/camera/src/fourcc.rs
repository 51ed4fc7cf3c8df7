//! The pixel formats a camera may deliver, by their V4L2 four-character codes.

use serde::{Deserialize, Serialize};

/// A camera-side pixel format this crate converts to RGB8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fourcc {
    /// Packed 4:2:2 YUV (`YUYV`, also called YUY2): `Y0 U Y1 V` for each pair of pixels;
    /// every UVC camera offers it.
    #[default]
    Yuyv,
    /// Semi-planar 4:2:0 YUV (`NV12`): a full-size Y plane, then one plane of interleaved
    /// `U V` samples at half the width and half the height.
    Nv12,
    /// Motion JPEG (`MJPG`): every frame a JPEG image (UVC cameras may leave out the
    /// Huffman tables, which then are the JPEG standard's defaults).
    Mjpeg,
}

impl Fourcc {
    /// Every format, in the order the config documents them.
    pub const ALL: [Fourcc; 3] = [Fourcc::Yuyv, Fourcc::Nv12, Fourcc::Mjpeg];

    /// The four characters V4L2 names the format with.
    pub const fn chars(self) -> [u8; 4] {
        match self {
            Fourcc::Yuyv => *b"YUYV",
            Fourcc::Nv12 => *b"NV12",
            Fourcc::Mjpeg => *b"MJPG",
        }
    }

    /// The V4L2 code (`v4l2_fourcc(a, b, c, d)`: the characters little-endian in a `u32`).
    pub const fn code(self) -> u32 {
        u32::from_le_bytes(self.chars())
    }

    /// The format of a V4L2 code, if it is one of these.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.code() == code)
    }

    /// The config spelling (`yuyv`, `nv12`, `mjpeg`).
    pub const fn as_str(self) -> &'static str {
        match self {
            Fourcc::Yuyv => "yuyv",
            Fourcc::Nv12 => "nv12",
            Fourcc::Mjpeg => "mjpeg",
        }
    }

    /// Whether the format carries chroma for pairs of columns (so the width must be even).
    pub const fn needs_even_width(self) -> bool {
        matches!(self, Fourcc::Yuyv | Fourcc::Nv12)
    }

    /// Whether the format carries chroma for pairs of rows (so the height must be even).
    pub const fn needs_even_height(self) -> bool {
        matches!(self, Fourcc::Nv12)
    }
}

impl std::fmt::Display for Fourcc {
    /// The V4L2 name (`YUYV`, `NV12`, `MJPG`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&code_name(self.code()))
    }
}

/// A V4L2 code as its four characters when they are printable (`H264`), else in hex.
pub fn code_name(code: u32) -> String {
    let chars = code.to_le_bytes();
    if chars.iter().all(|c| c.is_ascii_graphic() || *c == b' ') {
        chars.iter().map(|&c| char::from(c)).collect::<String>().trim_end().to_owned()
    } else {
        format!("{code:#010x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_v4l2s() {
        // From linux/videodev2.h: v4l2_fourcc('Y', 'U', 'Y', 'V') = 0x56595559.
        assert_eq!(Fourcc::Yuyv.code(), 0x5659_5559);
        assert_eq!(Fourcc::Nv12.code(), 0x3231_564e);
        assert_eq!(Fourcc::Mjpeg.code(), 0x4750_4a4d);
        for f in Fourcc::ALL {
            assert_eq!(Fourcc::from_code(f.code()), Some(f));
        }
        assert_eq!(Fourcc::from_code(u32::from_le_bytes(*b"H264")), None);
    }

    #[test]
    fn codes_print_as_their_characters() {
        assert_eq!(code_name(Fourcc::Mjpeg.code()), "MJPG");
        assert_eq!(code_name(u32::from_le_bytes(*b"Y16 ")), "Y16");
        assert_eq!(code_name(7), "0x00000007");
    }

    #[test]
    fn config_spelling() {
        #[derive(Deserialize)]
        struct T {
            f: Fourcc,
        }
        for f in Fourcc::ALL {
            let t: T = toml::from_str(&format!("f = \"{}\"", f.as_str())).unwrap();
            assert_eq!(t.f, f);
        }
        assert!(toml::from_str::<T>("f = \"h264\"").is_err());
    }
}
