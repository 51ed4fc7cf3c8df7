//! Decoding, NMS and class mapping through ONNX Runtime with model (a), the test model
//! whose output depends on the image in a known way: every bright rectangle is one box of
//! its colour's class.

mod common;

use glide_detection::{victim_classes, Detector, FrameRef, Label};
use glide_messages::shm::PixelFormat;

use common::{config, render, Target};

/// Frame sizes: landscape, portrait, square; gains from 2/3 to 1.
const SIZES: [(u32, u32); 6] = [(640, 480), (480, 640), (640, 640), (960, 540), (720, 960), (800, 800)];

fn check(found: &[glide_detection::Detection], targets: &[Target], what: &str) {
    assert_eq!(found.len(), targets.len(), "{what}: {} boxes for {} targets: {found:?}", found.len(), targets.len());
    for t in targets {
        let hit = found
            .iter()
            .find(|d| d.class == t.class && d.bbox.iter().zip(t.bbox).all(|(a, b)| (a - b as f32).abs() <= 2.0));
        assert!(hit.is_some(), "{what}: target {t:?} not found within 2 px in {found:?}");
    }
}

#[test]
fn every_target_is_found_where_it_is_and_nothing_else() {
    let mut det = Detector::load(&config("squares-640.onnx"), &victim_classes()).unwrap();
    assert_eq!(det.model().input_size, 640, "the input size comes from the model");
    assert_eq!(det.model().names, ["pedestrian", "car", "building"], "names come from the metadata");
    let mut touching = 0;
    for seed in 0..50u64 {
        let (w, h) = SIZES[seed as usize % SIZES.len()];
        let (img, targets) = render(seed, w, h);
        touching += targets.iter().any(|t| t.bbox[0] == 0 || t.bbox[1] == 0 || t.bbox[2] == w || t.bbox[3] == h) as u32;
        let frame = FrameRef { width: w, height: h, stride: w * 3, format: PixelFormat::Rgb8, bytes: &img };
        let found = det.detect(&frame).unwrap().to_vec();
        check(&found, &targets, &format!("seed {seed} ({w}x{h})"));
    }
    assert!(touching >= 10, "only {touching} images have a target at the padding");
}

#[test]
fn bgr_frames_give_the_same_boxes_and_classes_map_to_labels() {
    let mut det = Detector::load(&config("squares-640.onnx"), &victim_classes()).unwrap();
    let (mut img, targets) = render(7, 960, 540);
    for px in img.chunks_exact_mut(3) {
        px.swap(0, 2);
    }
    let frame = FrameRef { width: 960, height: 540, stride: 960 * 3, format: PixelFormat::Bgr8, bytes: &img };
    let found = det.detect(&frame).unwrap().to_vec();
    check(&found, &targets, "BGR");
    // Red is `pedestrian`: a victim; green (`car`) and blue (`building`) mean nothing here.
    for d in &found {
        let want = (d.class == 0).then_some(Label::Victim);
        assert_eq!(det.classes().label(d.class), want);
    }
}
