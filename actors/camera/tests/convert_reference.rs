//! The conversions against an independent implementation: OpenCV (`tests/reference.py`, run
//! with the project's `.venv`) makes YUYV, NV12 and JPEG frames and converts them to RGB8;
//! ours must give the same pixels, whatever the row pitch in and out.
//!
//! Needs OpenCV and numpy in Python: run scripts/setup, or point `GLIDE_PYTHON` at an
//! interpreter that has them. Without them this test fails, saying so.

use std::path::{Path, PathBuf};
use std::process::Command;

use glide_camera::{Converter, Fourcc, RawFrame};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The project's Python (`GLIDE_PYTHON`, else `.venv/bin/python`), able to import OpenCV.
fn python() -> PathBuf {
    let python = std::env::var_os("GLIDE_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    match Command::new(&python).args(["-c", "import cv2, numpy"]).output() {
        Ok(out) if out.status.success() => python,
        _ => panic!(
            "{} cannot import cv2 and numpy: run scripts/setup (or set GLIDE_PYTHON to a Python with \
             opencv-python-headless and numpy)",
            python.display()
        ),
    }
}

struct Case {
    name: String,
    format: Fourcc,
    width: u32,
    height: u32,
    stride: usize,
    input: Vec<u8>,
    expected: Vec<u8>,
}

/// Run the script into a temporary folder and read its cases.
fn cases() -> Vec<Case> {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference.py");
    let out = Command::new(python()).arg(&script).arg(dir.path()).output().unwrap();
    assert!(out.status.success(), "reference.py failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let list = std::fs::read_to_string(dir.path().join("cases.txt")).unwrap();
    list.lines()
        .map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            let format = match f[1] {
                "yuyv" => Fourcc::Yuyv,
                "nv12" => Fourcc::Nv12,
                "mjpeg" => Fourcc::Mjpeg,
                other => panic!("unknown format {other}"),
            };
            Case {
                name: f[0].to_owned(),
                format,
                width: f[2].parse().unwrap(),
                height: f[3].parse().unwrap(),
                stride: f[4].parse().unwrap(),
                input: std::fs::read(dir.path().join(format!("{}.in", f[0]))).unwrap(),
                expected: std::fs::read(dir.path().join(format!("{}.rgb", f[0]))).unwrap(),
            }
        })
        .collect()
}

/// `rows` rows of `row` bytes from packed `data`, re-laid with `pad` bytes after each.
fn pad_rows(data: &[u8], row: usize, pad: usize) -> Vec<u8> {
    data.chunks(row).flat_map(|r| r.iter().copied().chain(std::iter::repeat_n(0xEE, pad))).collect()
}

/// Largest and mean absolute difference between our RGB8 rows (of `stride`) and the packed
/// reference.
fn difference(ours: &[u8], stride: usize, reference: &[u8], width: u32) -> (u8, f64) {
    let row = width as usize * 3;
    let (mut max, mut sum) = (0u8, 0u64);
    for (o, r) in ours.chunks(stride).zip(reference.chunks(row)) {
        for (a, b) in o[..row].iter().zip(r) {
            let d = a.abs_diff(*b);
            max = max.max(d);
            sum += u64::from(d);
        }
    }
    (max, sum as f64 / reference.len() as f64)
}

#[test]
fn conversions_match_opencv() {
    let cases = cases();
    assert_eq!(cases.len(), 9, "every case of reference.py");
    let mut converter = Converter::new();
    for c in &cases {
        let row = c.width as usize * 3;
        assert_eq!(c.expected.len(), row * c.height as usize, "{}", c.name);
        // Packed rows, then padded ones on both sides (a driver's pitch, a loan's stride).
        for (in_pad, out_pad) in [(0, 0), (10, 7)] {
            let (input, stride) = match c.format {
                Fourcc::Mjpeg => (c.input.clone(), 0),
                _ => (pad_rows(&c.input, c.stride, in_pad), c.stride + in_pad),
            };
            let out_stride = row + out_pad;
            let mut ours = vec![0u8; out_stride * c.height as usize];
            let frame = RawFrame { data: &input, width: c.width, height: c.height, stride };
            converter.convert(c.format, frame, &mut ours, out_stride).unwrap_or_else(|e| panic!("{}: {e}", c.name));
            let (max, mean) = difference(&ours, out_stride, &c.expected, c.width);
            println!("{} (pad {in_pad}/{out_pad}): max |Δ| {max}, mean {mean:.3}", c.name);
            let (max_allowed, mean_allowed) = match c.format {
                // The same fixed point as OpenCV's: identical.
                Fourcc::Yuyv | Fourcc::Nv12 => (0, 0.0),
                // Two JPEG decoders (IDCT, chroma upsampling and colour rounding differ);
                // measured here: at most 4, mean 0.37 (4:2:0).
                Fourcc::Mjpeg => (6, 0.6),
            };
            assert!(max <= max_allowed && mean <= mean_allowed, "{}: max |Δ| {max}, mean {mean:.3}", c.name);
        }
    }
}
