//! The built-in camera source in a live UAV: `glide run --simulate` with `[camera_source]
//! kind = "folder"` and the detector on, and no other camera process. The folder's image
//! reaches the detector through the vehicle's camera service and the detector finds exactly
//! the rectangles drawn in it.

use std::path::{Path, PathBuf};

mod support;
use support::{counter, root, run_simulated, stop, until};

/// Targets of the squares model: red, green, blue rectangles (x1, y1, x2, y2), on grey.
const TARGETS: [([u32; 4], [u8; 3]); 3] =
    [([20, 30, 80, 110], [235, 25, 20]), ([300, 200, 400, 260], [20, 230, 30]), ([560, 400, 640, 480], [25, 30, 240])];

fn write_frame(path: &Path) {
    let img = image::RgbImage::from_fn(640, 480, |x, y| {
        let inside = |b: &[u32; 4]| (b[0]..b[2]).contains(&x) && (b[1]..b[3]).contains(&y);
        image::Rgb(TARGETS.iter().find(|(b, _)| inside(b)).map_or([24, 24, 24], |(_, c)| *c))
    });
    img.save(path).unwrap();
}

/// A uav-search config in `dir` replaying `dir/frames` into its camera service, with the
/// detector on the squares model.
fn config(dir: &Path) -> PathBuf {
    let port = support::free_port();
    let prefix = format!("glide/camfolder-{}/uav-search", std::process::id());
    let lib = root().join(".tools/onnxruntime/libonnxruntime.so");
    let model = root().join("models/squares-640.onnx");
    assert!(lib.is_file() && model.is_file(), "run scripts/setup");
    let path = dir.join("uav-search.toml");
    std::fs::write(
        &path,
        format!(
            "[vehicle]\nname = \"uav-search\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n[autopilot]\nconnection = \
             \"udpin:127.0.0.1:{port}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n[camera_source]\nkind = \"folder\"\n\n\
             [camera_source.folder]\npath = \"frames\"\nrate_hz = 10.0\nloop = true\n\n[detection]\nenabled = true\n\
             model = \"{}\"\nlibrary = \"{}\"\nwarmup_runs = 1\n",
            dir.display(),
            model.display(),
            lib.display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_folder_of_frames_feeds_the_detector() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("frames")).unwrap();
    write_frame(&dir.path().join("frames/000.png"));
    let cfg = config(dir.path());
    let glide = run_simulated(&cfg, Some(&dir.path().join("glide.log")), &[]);

    let s = until(&cfg, "frames detected", |s| counter(s, "uav-search/detection", "processed") >= 3);
    assert_eq!(s["panels"]["camera"]["state"], "running", "{}", s["panels"]["camera"]);
    assert_eq!(s["panels"]["detection"]["last_detections"], TARGETS.len(), "{}", s["panels"]["detection"]);
    assert!(counter(&s, "uav-search/camera", "frames") >= 3);
    assert_eq!(counter(&s, "uav-search/camera", "errors"), 0);
    let alarms = s["alarms"].as_array().unwrap();
    assert!(!alarms.iter().any(|a| a["key"] == "camera/unavailable"), "{alarms:?}");
    stop(glide);
}
