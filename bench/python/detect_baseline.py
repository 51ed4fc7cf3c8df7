#!/usr/bin/env python3
"""Python baseline for the Rust YOLO detection-path benchmark.

The Rust benchmark of GLIDE's detection path (letterbox -> ONNX inference ->
decode + NMS) reports its figures as ratios against this script, run in the
same session on the same frames, because ratios survive a noisy machine and
absolute times do not. This script is therefore deliberately *not* clever: it
is the pipeline most users would write in Python with OpenCV, NumPy and
onnxruntime, following what ultralytics does for YOLOv8/YOLO11 exports.

Per frame, three stages are timed separately with time.perf_counter_ns:

1. preprocess  -- ultralytics-style letterbox: gain r = min(S/H, S/W), resize
   to (round(W*r), round(H*r)) with cv2.INTER_LINEAR (only when the size
   changes), pad to S x S with (114, 114, 114) split as ultralytics does
   (round(d/2 - 0.1) before, round(d/2 + 0.1) after), then HWC -> CHW,
   float32 / 255, batch dimension, contiguous. The frames are RGB already, so
   there is no colour conversion.
2. inference   -- onnxruntime InferenceSession.run on CPUExecutionProvider
   only (intra-op threads = --threads, inter-op threads = 1, ORT_ENABLE_ALL,
   sequential execution).
3. postprocess -- output0 [1, 4+nc, K] transposed to [K, 4+nc]; best class and
   its score per candidate; keep score >= --score; cx,cy,w,h -> x1,y1,x2,y2;
   class-aware NMS (cv2.dnn.NMSBoxesBatched when this OpenCV has it, else a
   vectorised NumPy NMS per class); at most --max-det by score; boxes mapped
   back to frame pixels (minus the pad offsets, divided by the gain) and
   clipped to the frame.

Input: FILE holds N raw frames, each H x W x 3 uint8 RGB, row-major, back to
back. The frames are cycled R times (by default enough that at least 100
frames are measured); the first --warmup iterations run but are not measured.

Output: exactly one line of JSON on stdout (stage percentiles in ms, the
library versions and which NMS was used); everything else goes to stderr.
--dump-detections FILE.json writes the kept detections of the first frame, in
frame pixels, so the Rust side can check that it finds the same boxes.

Example:
  .venv/bin/python bench/python/detect_baseline.py --frames /tmp/frames.rgb \\
      --width 1920 --height 1080 --count 4 --model yolo11n.onnx --threads 1
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import cv2
import numpy as np
import onnxruntime as ort

IMPL = "python-opencv-onnxruntime"
PAD_VALUE = (114, 114, 114)  # ultralytics' letterbox fill colour
MIN_MEASURED = 100  # default --repeat makes at least this many measured frames


def log(*args: object) -> None:
    """Diagnostics go to stderr; stdout carries only the JSON summary line."""
    print(*args, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------
# Preprocess: letterbox + blob
# --------------------------------------------------------------------------


class Letterbox:
    """The ultralytics LetterBox geometry for one frame size, computed once.

    Holds the gain, the unpadded size and the four pad widths; `__call__`
    turns one H x W x 3 uint8 RGB frame into the [1, 3, S, S] float32 blob.
    """

    def __init__(self, width: int, height: int, size: int) -> None:
        self.size = size
        # Gain (scale-up allowed, as in ultralytics' default predictor).
        self.gain = min(size / height, size / width)
        # Unpadded size as (w, h), rounded the way ultralytics does.
        self.new_w = int(round(width * self.gain))
        self.new_h = int(round(height * self.gain))
        self.needs_resize = (self.new_w, self.new_h) != (width, height)
        # Padding split on both sides; the +-0.1 puts an odd pixel after.
        dw = (size - self.new_w) / 2
        dh = (size - self.new_h) / 2
        self.top, self.bottom = int(round(dh - 0.1)), int(round(dh + 0.1))
        self.left, self.right = int(round(dw - 0.1)), int(round(dw + 0.1))

    def __call__(self, frame: np.ndarray) -> np.ndarray:
        img = frame
        if self.needs_resize:
            img = cv2.resize(img, (self.new_w, self.new_h), interpolation=cv2.INTER_LINEAR)
        img = cv2.copyMakeBorder(
            img, self.top, self.bottom, self.left, self.right,
            cv2.BORDER_CONSTANT, value=PAD_VALUE,
        )
        # HWC -> CHW, converted to float32 in one contiguous copy, then /255
        # in place (ultralytics divides, so the values match bit for bit).
        blob = np.ascontiguousarray(img.transpose(2, 0, 1), dtype=np.float32)
        blob /= 255.0
        return np.ascontiguousarray(blob[None])  # [1, 3, S, S]; already contiguous


# --------------------------------------------------------------------------
# Postprocess: decode + class-aware NMS + map back to the frame
# --------------------------------------------------------------------------


def nms_numpy(boxes: np.ndarray, scores: np.ndarray, classes: np.ndarray, iou: float) -> np.ndarray:
    """Greedy class-aware NMS, vectorised over the boxes of each class.

    boxes are x1,y1,x2,y2 (float64). A box is suppressed by a higher-scoring
    box of the same class when their IoU is > iou (torchvision's and
    OpenCV's rule). Returns the kept indices ordered by descending score,
    ties by index, which is the order cv2.dnn.NMSBoxesBatched returns.
    """
    areas = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    kept: list[int] = []
    for c in np.unique(classes):
        idx = np.flatnonzero(classes == c)
        order = idx[np.argsort(-scores[idx], kind="stable")]
        while order.size:
            i = order[0]
            kept.append(int(i))
            rest = order[1:]
            w = np.minimum(boxes[i, 2], boxes[rest, 2]) - np.maximum(boxes[i, 0], boxes[rest, 0])
            h = np.minimum(boxes[i, 3], boxes[rest, 3]) - np.maximum(boxes[i, 1], boxes[rest, 1])
            inter = np.clip(w, 0.0, None) * np.clip(h, 0.0, None)
            union = areas[i] + areas[rest] - inter
            overlap = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
            order = rest[overlap <= iou]
    keep = np.asarray(kept, dtype=np.int64)
    return keep[np.lexsort((keep, -scores[keep]))]


class Postprocess:
    """Decodes output0 into detections in frame pixels."""

    def __init__(self, lb: Letterbox, width: int, height: int,
                 score: float, iou: float, max_det: int, use_cv2: bool) -> None:
        self.lb = lb
        self.width, self.height = width, height
        self.score, self.iou, self.max_det = score, iou, max_det
        self.use_cv2 = use_cv2
        # OpenCV keeps scores strictly greater than its threshold; the float32
        # just below --score makes that "score >= --score" for float32 scores.
        self.cv2_score = float(np.nextafter(np.float32(score), np.float32(-np.inf)))

    def __call__(self, output: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """output: [1, 4+nc, K]. Returns (boxes [n,4] x1y1x2y2, scores [n], classes [n])."""
        pred = output[0].T  # [K, 4+nc] (a view)
        # Best class score per candidate; threshold before the argmax so the
        # argmax only runs over the survivors.
        best = pred[:, 4:].max(axis=1)
        mask = best >= self.score
        cand = pred[mask]  # [M, 4+nc]
        scores = best[mask]
        classes = cand[:, 4:].argmax(axis=1).astype(np.int32)

        # cx, cy, w, h (input pixels) -> x1, y1, x2, y2.
        cx, cy, w, h = cand[:, 0], cand[:, 1], cand[:, 2], cand[:, 3]
        x1, y1 = cx - w / 2, cy - h / 2
        boxes = np.stack([x1, y1, x1 + w, y1 + h], axis=1)

        # Class-aware NMS, at most max_det kept (both NMS return by score).
        # top_k is not used: older OpenCV applies it before NMS, not after.
        if self.use_cv2:
            xywh = np.stack([x1, y1, w, h], axis=1).astype(np.float64)  # cv::Rect2d
            keep = np.asarray(
                cv2.dnn.NMSBoxesBatched(xywh, scores, classes, self.cv2_score, self.iou),
                dtype=np.int64,
            ).reshape(-1)
        else:
            keep = nms_numpy(boxes.astype(np.float64), scores, classes, self.iou)
        keep = keep[: self.max_det]
        boxes, scores, classes = boxes[keep], scores[keep], classes[keep]

        # Back to frame pixels: remove the padding, undo the gain, clip.
        boxes[:, [0, 2]] -= self.lb.left
        boxes[:, [1, 3]] -= self.lb.top
        boxes /= self.lb.gain
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0, self.width)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, self.height)
        return boxes, scores, classes


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------


def make_session(model: str, threads: int) -> ort.InferenceSession:
    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    return ort.InferenceSession(model, sess_options=so, providers=["CPUExecutionProvider"])


def model_io(sess: ort.InferenceSession) -> tuple[str, str, int]:
    """Input name, output name and the square input size S from the model."""
    inputs = {i.name: i for i in sess.get_inputs()}
    outputs = [o.name for o in sess.get_outputs()]
    inp = inputs.get("images") or sess.get_inputs()[0]
    out = "output0" if "output0" in outputs else outputs[0]
    shape = inp.shape
    if len(shape) != 4 or not all(isinstance(d, int) for d in shape[2:]) or shape[2] != shape[3]:
        raise SystemExit(f"model input {inp.name!r} has shape {shape}; need [1, 3, S, S] with a fixed S")
    return inp.name, out, int(shape[2])


def stats_ms(ns: np.ndarray) -> dict[str, float]:
    ms = ns.astype(np.float64) / 1e6
    return {
        "p50": float(np.percentile(ms, 50)),
        "p99": float(np.percentile(ms, 99)),
        "max": float(ms.max()),
        "mean": float(ms.mean()),
    }


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Python (OpenCV + onnxruntime) baseline of the YOLO detection path.")
    p.add_argument("--frames", required=True, help="raw frames: COUNT x H x W x 3 uint8 RGB")
    p.add_argument("--width", type=int, required=True)
    p.add_argument("--height", type=int, required=True)
    p.add_argument("--count", type=int, required=True, help="number of frames in --frames")
    p.add_argument("--model", required=True, help="ONNX model: images [1,3,S,S] -> output0 [1,4+nc,K]")
    p.add_argument("--threads", type=int, default=1, help="onnxruntime intra-op threads")
    p.add_argument("--score", type=float, default=0.25, help="keep candidates with score >= this")
    p.add_argument("--iou", type=float, default=0.7, help="NMS IoU threshold")
    p.add_argument("--max-det", type=int, default=300)
    p.add_argument("--warmup", type=int, default=3, help="iterations run but not measured")
    p.add_argument("--repeat", type=int, default=None,
                   help=f"times the frames are cycled (default: enough for >= {MIN_MEASURED} measured)")
    p.add_argument("--nms", choices=["auto", "cv2", "numpy"], default="auto",
                   help="auto: cv2.dnn.NMSBoxesBatched if available, else numpy")
    p.add_argument("--dump-detections", metavar="FILE.json",
                   help="write the first frame's detections (frame pixels) as JSON")
    a = p.parse_args(argv)
    if min(a.width, a.height, a.count, a.threads) < 1 or a.warmup < 0 or a.max_det < 0:
        p.error("--width, --height, --count, --threads must be >= 1; --warmup, --max-det >= 0")
    if a.repeat is None:
        a.repeat = max(1, math.ceil((MIN_MEASURED + a.warmup) / a.count))
    if a.repeat < 1 or a.count * a.repeat <= a.warmup:
        p.error("--count x --repeat must exceed --warmup")
    return a


def main(argv: list[str] | None = None) -> None:
    a = parse_args(argv)

    # Frames: read once into memory, so no stage pays for page faults.
    frame_bytes = a.width * a.height * 3
    frames = np.fromfile(a.frames, dtype=np.uint8, count=a.count * frame_bytes)
    if frames.size != a.count * frame_bytes:
        raise SystemExit(f"{a.frames}: {frames.size} bytes, need {a.count} x {frame_bytes}")
    frames = frames.reshape(a.count, a.height, a.width, 3)

    has_batched = hasattr(cv2, "dnn") and hasattr(cv2.dnn, "NMSBoxesBatched")
    if a.nms == "cv2" and not has_batched:
        raise SystemExit(f"OpenCV {cv2.__version__} has no cv2.dnn.NMSBoxesBatched")
    use_cv2 = has_batched if a.nms == "auto" else a.nms == "cv2"

    sess = make_session(a.model, a.threads)
    in_name, out_name, size = model_io(sess)
    lb = Letterbox(a.width, a.height, size)
    post = Postprocess(lb, a.width, a.height, a.score, a.iou, a.max_det, use_cv2)

    total = a.count * a.repeat
    log(f"[detect_baseline] model={a.model} in={in_name} out={out_name} S={size} "
        f"providers={sess.get_providers()} threads={a.threads} cv2_threads={cv2.getNumThreads()}")
    log(f"[detect_baseline] frame={a.width}x{a.height} gain={lb.gain:.6f} "
        f"unpadded={lb.new_w}x{lb.new_h} pad(l,r,t,b)=({lb.left},{lb.right},{lb.top},{lb.bottom}) "
        f"iterations={total} warmup={a.warmup} nms={'cv2' if use_cv2 else 'numpy'}")

    n = total - a.warmup
    pre_ns = np.empty(n, dtype=np.int64)
    inf_ns = np.empty(n, dtype=np.int64)
    post_ns = np.empty(n, dtype=np.int64)
    n_det = np.empty(n, dtype=np.int64)
    first = None

    clock = time.perf_counter_ns
    for it in range(total):
        frame = frames[it % a.count]
        t0 = clock()
        blob = lb(frame)
        t1 = clock()
        output = sess.run([out_name], {in_name: blob})[0]
        t2 = clock()
        boxes, scores, classes = post(output)
        t3 = clock()
        if it == 0:
            first = (boxes, scores, classes)
            log(f"[detect_baseline] output0 shape={output.shape} first-frame detections={len(scores)}")
        m = it - a.warmup
        if m >= 0:
            pre_ns[m], inf_ns[m], post_ns[m] = t1 - t0, t2 - t1, t3 - t2
            n_det[m] = len(scores)

    if a.dump_detections:
        boxes, scores, classes = first
        dets = [{"class": int(c), "score": float(s), "box": [float(v) for v in b]}
                for b, s, c in zip(boxes, scores, classes)]
        with open(a.dump_detections, "w") as f:
            json.dump(dets, f)
        log(f"[detect_baseline] wrote {len(dets)} detections of frame 0 to {a.dump_detections}")

    summary = {
        "impl": IMPL,
        "model": a.model,
        "imgsz": size,
        "frame": [a.width, a.height],
        "frames": n,
        "threads": a.threads,
        "nms": "cv2.dnn.NMSBoxesBatched" if use_cv2 else "numpy",
        "opencv": cv2.__version__,
        "onnxruntime": ort.__version__,
        "numpy": np.__version__,
        "preprocess_ms": stats_ms(pre_ns),
        "inference_ms": stats_ms(inf_ns),
        "postprocess_ms": stats_ms(post_ns),
        "pre_post_ms": stats_ms(pre_ns + post_ns),
        "detections_mean": float(n_det.mean()),
    }
    print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
