//! YOLOv8 / YOLO11 output → detections: per-candidate best class, score threshold,
//! class-aware NMS, `max_det`, boxes back to frame pixels.
//!
//! The output is `[1, 4 + nc, N]`: for each of N candidates (cx, cy, w, h) in input pixels,
//! then nc class scores (no objectness), stored channel by channel.

use crate::letterbox::Letterbox;

/// One detection in frame pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// The model's class index.
    pub class: u16,
    /// The class score, 0..1.
    pub score: f32,
    /// (x1, y1, x2, y2), frame pixels, clipped to the frame.
    pub bbox: [f32; 4],
}

/// Thresholds of the decoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodeParams {
    /// Candidates scoring below this are dropped.
    pub score_threshold: f32,
    /// A box overlapping a better one of its class by more than this IoU is suppressed.
    pub iou_threshold: f32,
    /// At most this many detections a frame, best first.
    pub max_det: usize,
}

/// Why an output tensor cannot be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The tensor is not `[1, 4 + nc, N]` with `nc ≥ 1`.
    #[error("model output has shape {0:?}; expected [1, 4 + classes, candidates] (a YOLOv8 / YOLO11 detect export)")]
    Shape(Vec<i64>),
}

/// The output layout `[1, 4 + nc, N]`, checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputLayout {
    /// Classes.
    pub classes: usize,
    /// Candidates.
    pub candidates: usize,
}

impl OutputLayout {
    /// The layout of a tensor of `shape`.
    pub fn of(shape: &[i64]) -> Result<Self, DecodeError> {
        match shape {
            [1, c, n] if *c > 4 && *n > 0 => Ok(Self { classes: *c as usize - 4, candidates: *n as usize }),
            _ => Err(DecodeError::Shape(shape.to_vec())),
        }
    }

    /// Floats in the tensor.
    pub fn len(&self) -> usize {
        (4 + self.classes) * self.candidates
    }

    /// Whether the tensor is empty (never, for a checked layout).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    class: u16,
    score: f32,
    /// Input pixels.
    bbox: [f32; 4],
}

/// The decoder's reused buffers.
#[derive(Debug, Default)]
pub struct Decoder {
    best_score: Vec<f32>,
    best_class: Vec<u16>,
    candidates: Vec<Candidate>,
    kept: Vec<Detection>,
    kept_input: Vec<(u16, [f32; 4])>,
    passed: usize,
}

impl Decoder {
    /// An empty decoder; buffers grow to the model's size on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Candidates that passed the score threshold in the last [`Decoder::run`] (before NMS).
    pub fn passed(&self) -> usize {
        self.passed
    }

    /// Decode `output` (laid out as `layout`) for a frame placed by `lb`.
    pub fn run(
        &mut self,
        output: &[f32],
        layout: OutputLayout,
        lb: &Letterbox,
        params: &DecodeParams,
    ) -> Result<&[Detection], DecodeError> {
        let n = layout.candidates;
        if output.len() != layout.len() {
            return Err(DecodeError::Shape(vec![1, 4 + layout.classes as i64, (output.len() / n.max(1)) as i64]));
        }
        // Best class per candidate, class plane by class plane (contiguous reads).
        self.best_score.clear();
        self.best_score.extend_from_slice(&output[4 * n..5 * n]);
        self.best_class.clear();
        self.best_class.resize(n, 0);
        for c in 1..layout.classes {
            let plane = &output[(4 + c) * n..(5 + c) * n];
            for ((best, class), &s) in self.best_score.iter_mut().zip(self.best_class.iter_mut()).zip(plane) {
                if s > *best {
                    *best = s;
                    *class = c as u16;
                }
            }
        }
        self.candidates.clear();
        for (i, (&score, &class)) in self.best_score.iter().zip(&self.best_class).enumerate() {
            // NaN fails the comparison and is dropped with the low scores.
            if score >= params.score_threshold {
                let (cx, cy, w, h) = (output[i], output[n + i], output[2 * n + i], output[3 * n + i]);
                if !(cx.is_finite() && cy.is_finite() && w.is_finite() && h.is_finite()) {
                    continue;
                }
                let bbox = [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0];
                self.candidates.push(Candidate { class, score, bbox });
            }
        }
        self.passed = self.candidates.len();
        self.candidates.sort_unstable_by(|a, b| b.score.total_cmp(&a.score));
        self.kept.clear();
        self.kept_input.clear();
        for cand in &self.candidates {
            if self.kept.len() >= params.max_det {
                break;
            }
            // Greedy NMS against the kept boxes of the same class, in input pixels (before
            // clipping, as ultralytics compares them).
            let suppressed =
                self.kept_input.iter().any(|(c, b)| *c == cand.class && iou(b, &cand.bbox) > params.iou_threshold);
            if !suppressed {
                self.kept_input.push((cand.class, cand.bbox));
                self.kept.push(Detection { class: cand.class, score: cand.score, bbox: lb.box_to_frame(cand.bbox) });
            }
        }
        Ok(&self.kept)
    }
}

/// Intersection over union of two (x1, y1, x2, y2) boxes; 0 for empty ones.
pub fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let area = |r: &[f32; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An output tensor with the given candidates (cx, cy, w, h, class, score).
    fn output(nc: usize, n: usize, cands: &[(f32, f32, f32, f32, usize, f32)]) -> Vec<f32> {
        let mut out = vec![0.0; (4 + nc) * n];
        for (i, &(cx, cy, w, h, c, s)) in cands.iter().enumerate() {
            out[i] = cx;
            out[n + i] = cy;
            out[2 * n + i] = w;
            out[3 * n + i] = h;
            out[(4 + c) * n + i] = s;
        }
        out
    }

    const PARAMS: DecodeParams = DecodeParams { score_threshold: 0.25, iou_threshold: 0.7, max_det: 300 };

    #[test]
    fn nms_is_per_class_and_boxes_map_back() {
        let lb = Letterbox::new(1280, 640, 640).unwrap(); // gain 0.5, pad (0, 160)
        let out = output(
            3,
            8,
            &[
                (100.0, 300.0, 40.0, 40.0, 0, 0.9),
                (102.0, 301.0, 40.0, 40.0, 0, 0.8), // same object, same class: suppressed
                (102.0, 301.0, 40.0, 40.0, 1, 0.7), // same box, other class: kept
                (400.0, 300.0, 20.0, 20.0, 2, 0.2), // below the threshold
                (630.0, 470.0, 40.0, 40.0, 2, 0.5), // runs off the frame: clipped
            ],
        );
        let mut d = Decoder::new();
        let dets = d.run(&out, OutputLayout::of(&[1, 7, 8]).unwrap(), &lb, &PARAMS).unwrap().to_vec();
        assert_eq!(d.passed(), 4);
        assert_eq!(dets.len(), 3);
        assert_eq!((dets[0].class, dets[0].score), (0, 0.9));
        assert_eq!(dets[0].bbox, [160.0, 240.0, 240.0, 320.0]);
        assert_eq!(dets[1].class, 1);
        assert_eq!(dets[2].bbox, [1220.0, 580.0, 1280.0, 640.0]);
    }

    #[test]
    fn max_det_keeps_the_best_and_bad_values_are_dropped() {
        let lb = Letterbox::new(640, 640, 640).unwrap();
        let mut cands: Vec<_> =
            (0..20).map(|i| (i as f32 * 30.0 + 10.0, 10.0, 8.0, 8.0, 0, 0.3 + i as f32 * 0.01)).collect();
        cands.push((f32::NAN, 10.0, 8.0, 8.0, 0, 0.99));
        cands.push((50.0, 50.0, 8.0, 8.0, 0, f32::NAN));
        let out = output(1, 24, &cands);
        let mut d = Decoder::new();
        let p = DecodeParams { max_det: 5, ..PARAMS };
        let dets = d.run(&out, OutputLayout::of(&[1, 5, 24]).unwrap(), &lb, &p).unwrap();
        assert_eq!(dets.len(), 5);
        assert!(dets.windows(2).all(|w| w[0].score >= w[1].score));
        assert!((dets[0].score - 0.49).abs() < 1e-6);
        assert!(dets.iter().all(|d| d.bbox.iter().all(|v| v.is_finite())));
    }

    #[test]
    fn layouts_are_checked() {
        assert_eq!(OutputLayout::of(&[1, 84, 8400]), Ok(OutputLayout { classes: 80, candidates: 8400 }));
        for bad in [vec![1, 4, 10], vec![2, 84, 8400], vec![1, 8400, 84, 1], vec![1, 84, 0]] {
            assert!(OutputLayout::of(&bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn iou_of_simple_boxes() {
        assert_eq!(iou(&[0.0, 0.0, 2.0, 2.0], &[1.0, 0.0, 3.0, 2.0]), 2.0 / 6.0);
        assert_eq!(iou(&[0.0, 0.0, 1.0, 1.0], &[2.0, 2.0, 3.0, 3.0]), 0.0);
        assert_eq!(iou(&[0.0, 0.0, 0.0, 0.0], &[0.0, 0.0, 0.0, 0.0]), 0.0);
    }
}
