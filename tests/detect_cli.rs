//! `glide detect` on rendered images through model (a) (scripts/make-models): the boxes it
//! prints are the targets drawn; the annotated PNG is written; a bad model is a clear error.

use std::path::PathBuf;
use std::process::Command;

const GLIDE: &str = env!("CARGO_BIN_EXE_glide");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn model() -> PathBuf {
    let m = root().join("models/squares-640.onnx");
    assert!(m.is_file(), "no {} (run scripts/setup)", m.display());
    m
}

/// A 960x540 image with five targets: red (class 0), green (1), blue (2), and two bars
/// (green, 400 px down; blue, 280 px across) longer than a box in most frames, as a wall seen
/// from above is.
fn image(dir: &std::path::Path) -> (PathBuf, Vec<(u16, [u32; 4])>) {
    let targets = vec![
        (0u16, [0u32, 100, 60, 190]),
        (1, [300, 200, 420, 260]),
        (2, [800, 480, 900, 540]),
        (1, [450, 20, 480, 420]),
        (2, [500, 300, 780, 320]),
    ];
    let colours = [[235u8, 25, 20], [20, 230, 30], [25, 30, 240]];
    let mut img = image::RgbImage::from_pixel(960, 540, image::Rgb([24, 24, 24]));
    for (c, b) in &targets {
        for y in b[1]..b[3] {
            for x in b[0]..b[2] {
                img.put_pixel(x, y, image::Rgb(colours[*c as usize]));
            }
        }
    }
    let path = dir.join("targets.png");
    img.save(&path).unwrap();
    (path, targets)
}

#[test]
fn prints_the_boxes_drawn_and_writes_the_annotated_image() {
    let dir = tempfile::tempdir().unwrap();
    let (img, targets) = image(dir.path());
    let out = dir.path().join("annotated.png");
    let run = Command::new(GLIDE)
        .args(["detect", "--json", "--model"])
        .arg(model())
        .arg("--image")
        .arg(&img)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let found = report["detections"].as_array().unwrap();
    assert_eq!(found.len(), targets.len(), "{report}");
    for (class, b) in &targets {
        let hit = found.iter().any(|d| {
            d["index"] == *class
                && d["box"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .zip(b)
                    .all(|(v, t)| (v.as_f64().unwrap() - f64::from(*t)).abs() <= 2.0)
        });
        assert!(hit, "target {class} {b:?} not in {report}");
    }
    assert_eq!(
        report["detections"][0]["class"].as_str().map(|c| ["pedestrian", "car", "building"].contains(&c)),
        Some(true)
    );
    assert_eq!(report["provider"], "cpu");
    assert_eq!(report["sha256"].as_str().unwrap().len(), 64);
    let drawn = image::open(&out).unwrap().to_rgb8();
    assert_eq!(drawn.dimensions(), (960, 540));
    // The image is there under the boxes.
    assert_eq!(drawn.get_pixel(350, 230).0, [20, 230, 30]);

    let lines = Command::new(GLIDE).args(["detect", "--model"]).arg(model()).arg("--image").arg(&img).output().unwrap();
    assert!(lines.status.success());
    let text = String::from_utf8(lines.stdout).unwrap();
    assert!(text.contains("5 detections"), "{text}");
    assert!(text.contains("building"), "{text}");
}

#[test]
fn missing_or_malformed_models_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (img, _) = image(dir.path());
    let missing = dir.path().join("nope.onnx");
    let run = Command::new(GLIDE).args(["detect", "--model"]).arg(&missing).arg("--image").arg(&img).output().unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("nope.onnx"), "{err}");
    let garbage = dir.path().join("garbage.onnx");
    std::fs::write(&garbage, b"not a model").unwrap();
    let run = Command::new(GLIDE).args(["detect", "--model"]).arg(&garbage).arg("--image").arg(&img).output().unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("garbage.onnx"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
