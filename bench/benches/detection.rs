//! Detection path: synthetic 1920×1080 RGB frames published at 30 Hz into iceoryx2 → a
//! detector thread running model (b) (YOLO11n-shaped, `models/yolo11n-{640,320}.onnx`) on
//! ONNX Runtime with one intra-op thread → the compact `FrameDetections` message (postcard)
//! pushed into a bounded channel that a "link" thread drains.
//!
//! Three threads per live run: the camera (sleeps until each 1/30 s tick, writes the next of
//! 8 distinct frames into a loan and sends it), the detector (takes the newest frame as the
//! detector process does, releasing older ones unread, counting the ones it skipped by `frame_id` gaps; pre-processes it in
//! place, drops the sample, infers, decodes, encodes and hands off) and the link. Per stage
//! p50 / p99 / max:
//!
//! * `transport`: the camera's publish (loan + write + send, from the capture time) plus the
//!   detector's pick-up (from the later of the send and the moment the detector asked for a
//!   frame, to holding it: the wake-up, or the drain of a queue) plus giving the frame back.
//!   The wait of a frame for a busy detector is not transport; it is `queue_wait`, and
//!   `frame_age` is capture → held with that wait in.
//! * `preprocess`, `inference`, `postprocess` (`Detector`'s three stages).
//! * `handoff`: building and encoding the `FrameDetections`, `try_send` into the link channel.
//! * `pipeline_overhead`: transport + preprocess + postprocess + handoff, per frame.
//!
//! Beside it, in the same run: the same live pipeline with a copying transport (each frame
//! `to_vec()`ed and sent through a std mpsc channel, the same transport stage measured that
//! way); and, in turn for `ROUNDS` rounds, our three stages over the same 8 frames in a
//! plain loop and `bench/python/detect_baseline.py` (OpenCV + NumPy pre/post-processing,
//! the onnxruntime package for inference, one intra-op thread) on the same frames, written
//! to a temp file. Ratios against Python are the median of the rounds' ratios. Last, on the
//! 320 model at the judged settings, the detection path (capture → the detections handed to
//! the link, p99) with a UAV's flight recorder beside it and without, interleaved (on, off,
//! on, off): the recorder's own subscriber takes the newest frame twice a second and records
//! it as a 640 px JPEG, and the link records each frame's detections as annotations. Targets are
//! reported as booleans, never asserted. Method: `bench/README.md`, section `detection`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use glide_bench::{print_summary, round3, Samples};
use glide_detection::protocol::{decode, encode};
use glide_detection::{DetectionConfig, Detector, FrameDetections, FrameRef, Label, StageTimes};
use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_recorder::camera::{annotations, camera_view, ViewBox};
use glide_recorder::foxglove::{self as fg, WellKnown};
use glide_recorder::{ChannelId, FileMetadata, Recorder, RecorderConfig, RecorderQueue, RecorderThread};
use glide_runtime::shm::{ImagePublisher, ImageSample, ImageSubscriber, ShmConfig, ShmNode, ShmReceiveError};
use serde_json::{json, Value};

const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;
const FRAME_BYTES: usize = WIDTH as usize * HEIGHT as usize * 3;
/// Distinct synthetic frames, cycled.
const RING: usize = 8;
/// Bright rectangles moving over the gradient.
const RECTS: usize = 40;
/// The camera's rate, and the fallback when the 320 model skips at it.
const RATE_HZ: f64 = 30.0;
const SLOW_RATE_HZ: f64 = 15.0;
/// Length of each live run.
const LIVE: Duration = Duration::from_secs(10);
/// Frames published in the first half second are not measured (first touch of the segments).
const LIVE_WARMUP_FRAMES: u64 = 15;
/// Inferences on a grey frame after loading a model.
const WARMUP_RUNS: u32 = 3;
/// The offline pass and the Python script: the ring cycled this often, the first few not measured.
const OFFLINE_REPEAT: usize = 8;
const OFFLINE_WARMUP: usize = 3;
/// Ours and the Python script in turn, this many times each.
const ROUNDS: usize = 3;
/// Messages the link channel holds.
const LINK_CAPACITY: usize = 8;
/// How long the detector waits for a frame before checking whether the camera stopped.
const RECEIVE_WAIT: Duration = Duration::from_millis(100);
/// ONNX Runtime intra-op threads (the other core runs the camera and the link).
const THREADS: u32 = 1;
/// The recorder's camera views per second (a UAV's `[recorder] camera_hz`) and width.
const RECORDER_CAMERA_HZ: f64 = 2.0;
const RECORDER_CAMERA_WIDTH: u32 = 640;
/// Runs with the recorder and without, interleaved.
const RECORDER_PAIRS: usize = 3;
/// The recorder may move the detection path's p99 by at most the larger of these.
const RECORDER_P99_SHARE: f64 = 0.05;
const RECORDER_P99_US: f64 = 200.0;
/// Targets (reported, not asserted).
const OVERHEAD_TARGET_US: f64 = 2000.0;
const PYTHON_SPEEDUP_TARGET: f64 = 5.0;
const INFERENCE_TOLERANCE: f64 = 0.05;
const FRAME_BUDGET_US: f64 = 30_000.0;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("bench/ has a parent").to_path_buf()
}

fn setup_missing(what: &str) -> ! {
    eprintln!("detection bench: {what}; run scripts/setup (it installs ONNX Runtime, the Python venv and the models)");
    std::process::exit(2);
}

// ---------------------------------------------------------------------------------------
// Synthetic frames
// ---------------------------------------------------------------------------------------

/// SplitMix64: a deterministic stream for the rectangles and the texture.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next_u64() % (hi - lo) as u64) as i64
    }
}

fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `RING` frames: a smooth colour gradient with mild texture (as `scripts/make-models`'
/// calibration frame) and `RECTS` bright rectangles, 16..160 px, each moving a few pixels
/// per frame.
fn synthetic_frames() -> Vec<Vec<u8>> {
    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    let mut base = vec![0u8; FRAME_BYTES];
    for y in 0..h {
        for x in 0..w {
            let (xf, yf) = (x as f32, y as f32);
            let rgb = [
                50.0 + 130.0 * xf / 1919.0 + 20.0 * (yf / 90.0).sin(),
                60.0 + 90.0 * yf / 1079.0 + 25.0 * (xf / 170.0).sin(),
                100.0 + 60.0 * ((xf + yf) / 300.0).cos(),
            ];
            for (c, v) in rgb.into_iter().enumerate() {
                let i = (y * w + x) * 3 + c;
                let noise = (mix(i as u64) % 13) as f32 - 6.0;
                base[i] = (v + noise).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    let mut rng = SplitMix(1080);
    let rects: Vec<[i64; 9]> = (0..RECTS)
        .map(|_| {
            let (rw, rh) = (rng.range(16, 160), rng.range(16, 160));
            let (x0, y0) = (rng.range(0, w as i64 - rw), rng.range(0, h as i64 - rh));
            let (vx, vy) = (rng.range(-12, 13), rng.range(-8, 9));
            [rw, rh, x0, y0, vx, vy, rng.range(150, 256), rng.range(150, 256), rng.range(150, 256)]
        })
        .collect();
    (0..RING as i64)
        .map(|k| {
            let mut f = base.clone();
            for &[rw, rh, x0, y0, vx, vy, r, g, b] in &rects {
                let x = (x0 + vx * k).rem_euclid(w as i64 - rw) as usize;
                let y = (y0 + vy * k).rem_euclid(h as i64 - rh) as usize;
                for row in y..y + rh as usize {
                    for px in f[(row * w + x) * 3..(row * w + x + rw as usize) * 3].chunks_exact_mut(3) {
                        px.copy_from_slice(&[r as u8, g as u8, b as u8]);
                    }
                }
            }
            f
        })
        .collect()
}

/// The frames back to back in a temp file for the Python script; removed on drop.
struct FramesFile(PathBuf);

impl FramesFile {
    fn write(frames: &[Vec<u8>]) -> Self {
        let path = std::env::temp_dir().join(format!("glide-bench-detection-{}.rgb", std::process::id()));
        std::fs::write(&path, frames.concat()).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        Self(path)
    }
}

impl Drop for FramesFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

// ---------------------------------------------------------------------------------------
// Transports: iceoryx2 zero copy, or a copy into a Vec through a channel
// ---------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transport {
    Shm,
    Copy,
}

type CopyMessage = (ImageHeader, Vec<u8>);

enum Camera {
    Shm(Box<ImagePublisher>),
    Copy(mpsc::Sender<CopyMessage>),
}

impl Camera {
    /// Publish one frame; returns how long writing its bytes took (into the loan, or the
    /// `to_vec` copy).
    fn publish(&self, header: ImageHeader, bytes: &[u8]) -> Duration {
        match self {
            Camera::Shm(p) => {
                let loan = p.loan(header, bytes.len()).expect("loan");
                let t0 = Instant::now();
                let written = loan.write_from_slice(bytes).expect("write");
                let write = t0.elapsed();
                written.send().expect("send");
                write
            }
            Camera::Copy(tx) => {
                let t0 = Instant::now();
                let copy = bytes.to_vec();
                let write = t0.elapsed();
                tx.send((header, copy)).expect("the detector hung up");
                write
            }
        }
    }
}

enum Frames {
    Shm(Box<ImageSubscriber>),
    Copy(mpsc::Receiver<CopyMessage>),
}

enum Held {
    Shm(ImageSample),
    Copy(CopyMessage),
}

impl Held {
    fn header(&self) -> ImageHeader {
        match self {
            Held::Shm(s) => *s.header(),
            Held::Copy((h, _)) => *h,
        }
    }

    fn bytes(&self) -> &[u8] {
        match self {
            Held::Shm(s) => s.payload(),
            Held::Copy((_, b)) => b,
        }
    }
}

impl Frames {
    /// The newest frame: drain what is queued and keep the last (the older ones are dropped
    /// here); when nothing is queued, wait up to `wait` for one.
    fn newest(&self, wait: Duration) -> Option<Held> {
        match self {
            Frames::Shm(sub) => {
                // As the detector process does: the newest, holding one sample at a time.
                let (newest, _) = sub.try_receive_newest().expect("receive");
                newest
                    .or_else(|| match sub.receive_timeout(wait) {
                        Ok(s) => Some(s),
                        Err(ShmReceiveError::Timeout { .. }) => None,
                        Err(e) => panic!("receive: {e}"),
                    })
                    .map(Held::Shm)
            }
            Frames::Copy(rx) => {
                let mut newest = None;
                while let Ok(m) = rx.try_recv() {
                    newest = Some(m);
                }
                newest.or_else(|| rx.recv_timeout(wait).ok()).map(Held::Copy)
            }
        }
    }
}

/// The camera service as a vehicle sizes it.
fn shm_config(prefix: &str) -> ShmConfig {
    ShmConfig { prefix: prefix.to_owned(), ..ShmConfig::default() }
}

// ---------------------------------------------------------------------------------------
// The flight recorder beside the pipeline
// ---------------------------------------------------------------------------------------

/// A UAV's flight recorder as the vehicle runs it: a rotating recorder with the default
/// settings (zstd, every chunk synced) behind its queue and writer thread; camera views and
/// detections as the vehicle records them.
struct BenchRecording {
    queue: RecorderQueue,
    thread: RecorderThread,
    /// How long each camera view took to make (downsample, JPEG, JSON).
    views: std::sync::Mutex<Samples>,
    camera: ChannelId,
    detections: ChannelId,
    epoch: Instant,
}

impl BenchRecording {
    fn open(dir: &Path) -> Self {
        let cfg = RecorderConfig { dir: dir.to_owned(), ..RecorderConfig::default() };
        let mut rec = Recorder::rotating(cfg, "uav-bench", FileMetadata::new()).expect("a recorder");
        let camera = rec.channel(WellKnown::CompressedImage.channel("/uav-bench/camera"));
        let detections = rec.channel(WellKnown::ImageAnnotations.channel("/uav-bench/detections"));
        let epoch = Instant::now();
        let (queue, thread) = RecorderQueue::spawn(rec, move || ns(epoch.elapsed())).expect("the writer thread");
        Self { queue, thread, views: std::sync::Mutex::new(Samples::with_capacity(64)), camera, detections, epoch }
    }

    fn camera(&self, header: &ImageHeader, pixels: &[u8]) {
        let t0 = Instant::now();
        let stamp = fg::Time::from_ns(header.capture_time_ns);
        let view = camera_view(header, pixels, RECORDER_CAMERA_WIDTH, stamp, "camera").expect("a camera view");
        let json = serde_json::to_vec(&view).expect("JSON");
        self.views.lock().expect("not poisoned").push(t0.elapsed());
        self.queue.push(ns(self.epoch.elapsed()), self.camera, json);
    }

    fn detections(&self, f: &FrameDetections) {
        let boxes: Vec<ViewBox> = f
            .detections
            .iter()
            .map(|d| ViewBox {
                bbox: d.bbox,
                label: format!("{} {:.2}", d.class, d.score),
                victim: d.label == Some(Label::Victim),
            })
            .collect();
        let a = annotations(&boxes, f.frame_size.0, RECORDER_CAMERA_WIDTH, fg::Time::from_ns(f.capture_time_ns));
        self.queue.push(ns(self.epoch.elapsed()), self.detections, serde_json::to_vec(&a).expect("JSON"));
    }

    /// Finish the file; what was recorded.
    fn close(self) -> Value {
        let (_, stats) = self.queue.health();
        let path = self.thread.close().expect("the recording closes");
        let bytes = path.as_ref().and_then(|p| std::fs::metadata(p).ok()).map_or(0, |m| m.len());
        let views = self.views.into_inner().expect("not poisoned");
        json!({
            "messages": stats.messages,
            "file_bytes": bytes,
            "views_dropped": stats.views_dropped,
            "camera_view_us": stage(&views),
        })
    }
}

// ---------------------------------------------------------------------------------------
// The live pipeline
// ---------------------------------------------------------------------------------------

/// What the detector thread notes per frame (nanoseconds since the run's epoch).
struct Record {
    frame_id: u64,
    ready_ns: u64,
    held_ns: u64,
    pre: Duration,
    release: Duration,
    inf: Duration,
    post: Duration,
    handoff: Duration,
    skipped: u64,
    candidates: u32,
    detections: usize,
    message_bytes: usize,
}

fn ns(d: Duration) -> u64 {
    d.as_nanos().min(u128::from(u64::MAX)) as u64
}

fn us32(d: Duration) -> u32 {
    d.as_micros().min(u128::from(u32::MAX)) as u32
}

fn stage(s: &Samples) -> Value {
    let mut v = s.summary();
    v["max_us"] = json!(round3(s.quantile_us(1.0)));
    v
}

/// One live run; returns its JSON and the figures the targets need.
struct LiveResult {
    json: Value,
    /// Capture → the detections handed to the link, p99.
    path_p99_us: f64,
    overhead_p99_us: f64,
    overhead_excl_write_p99_us: f64,
    processing_p99_us: f64,
    skipped: u64,
    transport: Samples,
}

/// `detector` (loaded with `threads` intra-op threads) fed by `transport` at `rate_hz`, for
/// `LIVE`; with `record`, a UAV's flight recorder beside it writing into that directory.
fn live(
    detector: &mut Detector,
    threads: u32,
    frames: &[Vec<u8>],
    transport: Transport,
    rate_hz: f64,
    shm: &(ShmNode, String),
    record: Option<&Path>,
) -> LiveResult {
    let recording = record.map(BenchRecording::open);
    let recorder_camera = match (&recording, &transport) {
        (Some(_), Transport::Shm) => {
            Some(ImageSubscriber::camera(&shm.0, &shm_config(&shm.1)).expect("recorder subscriber"))
        }
        _ => None,
    };
    let (camera, source) = match transport {
        Transport::Shm => {
            let cfg = shm_config(&shm.1);
            let sub = ImageSubscriber::camera(&shm.0, &cfg).expect("subscriber");
            let publisher = ImagePublisher::camera(&shm.0, &cfg).expect("publisher");
            (Camera::Shm(Box::new(publisher)), Frames::Shm(Box::new(sub)))
        }
        Transport::Copy => {
            let (tx, rx) = mpsc::channel();
            (Camera::Copy(tx), Frames::Copy(rx))
        }
    };
    let published = (LIVE.as_secs_f64() * rate_hz).round() as u64;
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let model_id = detector.model().hash_id();
    let meter = CpuMeter::now();
    let epoch = Instant::now();
    let done = AtomicBool::new(false);
    let (link_tx, link_rx) = mpsc::sync_channel::<Vec<u8>>(LINK_CAPACITY);

    let (times, late, records, link_dropped, link_received) = std::thread::scope(|s| {
        let done = &done;
        // The camera: sleep until the tick, write the frame, send it.
        let producer = s.spawn(move || {
            let mut times = Vec::with_capacity(published as usize);
            let mut late = Samples::with_capacity(published as usize);
            let start = Instant::now();
            for i in 0..published {
                let due = start + period.mul_f64(i as f64);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                late.push(Instant::now().saturating_duration_since(due));
                let capture = ns(epoch.elapsed());
                let header = ImageHeader {
                    frame_id: i,
                    capture_time_ns: capture,
                    width: WIDTH,
                    height: HEIGHT,
                    stride: WIDTH * 3,
                    pixel_format: PixelFormat::Rgb8 as u32,
                };
                let write = camera.publish(header, &frames[i as usize % RING]);
                times.push((capture, ns(epoch.elapsed()), write));
            }
            done.store(true, Ordering::Release);
            drop(camera);
            (times, late)
        });
        let recording = recording.as_ref();
        // The recorder's camera view: the newest frame at `RECORDER_CAMERA_HZ`, downsampled and
        // JPEG-encoded on its own thread, as a UAV's recorder does.
        if let (Some(rec), Some(sub)) = (recording, recorder_camera) {
            s.spawn(move || {
                glide_recorder::yield_to_the_vehicle();
                while !done.load(Ordering::Acquire) {
                    std::thread::sleep(Duration::from_secs_f64(1.0 / RECORDER_CAMERA_HZ));
                    if let Ok((Some(frame), _)) = sub.try_receive_newest() {
                        rec.camera(frame.header(), frame.payload());
                    }
                }
            });
        }
        // The link: drains the channel (decoding each message as a check); with the recorder,
        // each frame's detections are recorded as its annotations.
        let link = s.spawn(move || {
            let mut n = 0u64;
            for bytes in link_rx {
                let msg: FrameDetections = decode(&bytes).expect("a FrameDetections");
                if let Some(rec) = recording {
                    rec.detections(&msg);
                }
                std::hint::black_box(msg);
                n += 1;
            }
            n
        });
        // The detector.
        let det = s.spawn(move || {
            let mut records = Vec::new();
            let mut last: Option<u64> = None;
            let mut dets = Vec::new();
            let mut dropped = 0u64;
            loop {
                let ready_ns = ns(epoch.elapsed());
                let Some(frame) = source.newest(RECEIVE_WAIT) else {
                    if done.load(Ordering::Acquire) {
                        break;
                    }
                    continue;
                };
                let held_ns = ns(epoch.elapsed());
                let t0 = Instant::now();
                let h = frame.header();
                let view = FrameRef {
                    width: h.width,
                    height: h.height,
                    stride: h.stride,
                    format: PixelFormat::Rgb8,
                    bytes: frame.bytes(),
                };
                detector.preprocess(&view).expect("preprocess");
                let t1 = Instant::now();
                drop(frame);
                let t2 = Instant::now();
                detector.infer().expect("inference");
                let t3 = Instant::now();
                detector.postprocess_labelled(&mut dets).expect("postprocess");
                let t4 = Instant::now();
                let skipped = last.map_or(h.frame_id, |l| h.frame_id - l - 1);
                last = Some(h.frame_id);
                let msg = FrameDetections {
                    frame_id: h.frame_id,
                    capture_time_ns: h.capture_time_ns,
                    frame_size: (h.width, h.height),
                    model_id,
                    skipped,
                    times: StageTimes {
                        preprocess_us: us32(t1 - t0),
                        inference_us: us32(t3 - t2),
                        postprocess_us: us32(t4 - t3),
                    },
                    candidates: detector.candidates() as u32,
                    detections: std::mem::take(&mut dets),
                };
                let bytes = encode(&msg);
                let message_bytes = bytes.len();
                if link_tx.try_send(bytes).is_err() {
                    dropped += 1;
                }
                let t5 = Instant::now();
                records.push(Record {
                    frame_id: h.frame_id,
                    ready_ns,
                    held_ns,
                    pre: t1 - t0,
                    release: t2 - t1,
                    inf: t3 - t2,
                    post: t4 - t3,
                    handoff: t5 - t4,
                    skipped,
                    candidates: msg.candidates,
                    detections: msg.detections.len(),
                    message_bytes,
                });
                dets = msg.detections;
                dets.clear();
            }
            drop(link_tx);
            (records, dropped)
        });
        let (times, late) = producer.join().expect("camera thread");
        let (records, dropped) = det.join().expect("detector thread");
        let received = link.join().expect("link thread");
        (times, late, records, dropped, received)
    });

    let measured: Vec<&Record> = records.iter().filter(|r| r.frame_id >= LIVE_WARMUP_FRAMES).collect();
    let n = measured.len();
    let mut st: BTreeMap<&str, Samples> = [
        "transport",
        "transport_excl_write",
        "publish",
        "publish_write",
        "pickup",
        "queue_wait",
        "frame_age",
        "preprocess",
        "inference",
        "postprocess",
        "handoff",
        "pipeline_overhead",
        "pipeline_overhead_excl_write",
        "processing",
        "path",
    ]
    .into_iter()
    .map(|k| (k, Samples::with_capacity(n)))
    .collect();
    let mut push = |k: &str, d: Duration| st.get_mut(k).expect("a stage").push(d);
    for r in &measured {
        let (capture, sent, write) = times[r.frame_id as usize];
        // The frame waited for the busy detector from its send to the detector's next call
        // (no wait when the detector was already waiting; it may then hold the sample
        // before the camera's `send` returns, so `sent` is only an upper bound there).
        let queue_wait = r.ready_ns.saturating_sub(sent);
        let age = r.held_ns - capture;
        let transport = Duration::from_nanos(age - queue_wait) + r.release;
        push("transport", transport);
        push("transport_excl_write", transport.saturating_sub(write));
        push("publish", Duration::from_nanos(sent - capture));
        push("publish_write", write);
        push("pickup", Duration::from_nanos(r.held_ns.saturating_sub(sent.max(r.ready_ns))));
        push("queue_wait", Duration::from_nanos(queue_wait));
        push("frame_age", Duration::from_nanos(age));
        push("preprocess", r.pre);
        push("inference", r.inf);
        push("postprocess", r.post);
        push("handoff", r.handoff);
        push("pipeline_overhead", transport + r.pre + r.post + r.handoff);
        push("pipeline_overhead_excl_write", transport.saturating_sub(write) + r.pre + r.post + r.handoff);
        push("processing", r.pre + r.release + r.inf + r.post + r.handoff);
        push("path", Duration::from_nanos(age) + r.pre + r.release + r.inf + r.post + r.handoff);
    }
    let skipped: u64 = measured.iter().map(|r| r.skipped).sum();
    let last_id = records.last().map_or(0, |r| r.frame_id);
    let span_s = match (measured.first(), measured.last()) {
        (Some(a), Some(b)) if n > 1 => (b.held_ns - a.held_ns) as f64 / 1e9,
        _ => f64::NAN,
    };
    let mean = |f: &dyn Fn(&Record) -> f64| measured.iter().map(|r| f(r)).sum::<f64>() / n.max(1) as f64;
    let stages: serde_json::Map<String, Value> = st.iter().map(|(k, s)| ((*k).to_owned(), stage(s))).collect();
    let json = json!({
        "transport": match transport { Transport::Shm => "iceoryx2 zero copy", Transport::Copy => "to_vec + std mpsc" },
        "rate_hz": rate_hz,
        "intra_threads": threads,
        "stages": stages,
        "frames": {
            "published": published,
            "warmup_excluded": records.len() - n,
            "processed": n,
            "skipped": skipped,
            "skipped_fraction": round3(skipped as f64 / (n as u64 + skipped).max(1) as f64),
            "unprocessed_at_end": published.saturating_sub(last_id + 1),
            "link_received": link_received,
            "link_dropped": link_dropped,
        },
        "sustained_hz": round3(n.saturating_sub(1) as f64 / span_s),
        "camera_late_p99_us": round3(late.quantile_us(0.99)),
        "cpu_share_used_by_other_processes": meter.and_then(CpuMeter::others_since),
        "candidates_mean": round3(mean(&|r| f64::from(r.candidates))),
        "detections_mean": round3(mean(&|r| r.detections as f64)),
        "message_bytes_mean": round3(mean(&|r| r.message_bytes as f64)),
    });
    let recorded = recording.map(BenchRecording::close);
    let mut json = json;
    if let Some(r) = recorded {
        json["recorder"] = r;
    }
    LiveResult {
        path_p99_us: st["path"].quantile_us(0.99),
        overhead_p99_us: st["pipeline_overhead"].quantile_us(0.99),
        overhead_excl_write_p99_us: st["pipeline_overhead_excl_write"].quantile_us(0.99),
        processing_p99_us: st["processing"].quantile_us(0.99),
        skipped,
        transport: st.remove("transport").expect("a stage"),
        json,
    }
}

// ---------------------------------------------------------------------------------------
// Offline pass and the Python baseline
// ---------------------------------------------------------------------------------------

/// Our three stages over the same frames in a plain loop, as the Python script runs them:
/// (preprocess, inference, postprocess) per measured frame.
#[derive(Default)]
struct Offline {
    frames: Vec<[Duration; 3]>,
    detections: usize,
}

impl Offline {
    /// One pass: the ring `OFFLINE_REPEAT` times, the first `OFFLINE_WARMUP` frames not
    /// measured (the script's `--repeat` and `--warmup`).
    fn pass(&mut self, detector: &mut Detector, frames: &[Vec<u8>]) {
        let mut dets = Vec::new();
        for i in 0..RING * OFFLINE_REPEAT {
            let frame = FrameRef {
                width: WIDTH,
                height: HEIGHT,
                stride: WIDTH * 3,
                format: PixelFormat::Rgb8,
                bytes: &frames[i % RING],
            };
            dets.clear();
            let t0 = Instant::now();
            detector.preprocess(&frame).expect("preprocess");
            let t1 = Instant::now();
            detector.infer().expect("inference");
            let t2 = Instant::now();
            detector.postprocess_labelled(&mut dets).expect("postprocess");
            let t3 = Instant::now();
            if i >= OFFLINE_WARMUP {
                self.frames.push([t1 - t0, t2 - t1, t3 - t2]);
                self.detections += dets.len();
            }
        }
    }

    fn absorb(&mut self, other: Offline) {
        self.frames.extend(other.frames);
        self.detections += other.detections;
    }

    fn samples(&self, f: impl Fn(&[Duration; 3]) -> Duration) -> Samples {
        let mut s = Samples::with_capacity(self.frames.len());
        self.frames.iter().for_each(|t| s.push(f(t)));
        s
    }

    fn pre_post(&self) -> Samples {
        self.samples(|t| t[0] + t[2])
    }

    fn inference(&self) -> Samples {
        self.samples(|t| t[1])
    }

    fn json(&self) -> Value {
        json!({
            "frames": self.frames.len(),
            "preprocess": stage(&self.samples(|t| t[0])),
            "inference": stage(&self.inference()),
            "postprocess": stage(&self.samples(|t| t[2])),
            "pre_post": stage(&self.pre_post()),
            "detections_mean": round3(self.detections as f64 / self.frames.len().max(1) as f64),
        })
    }
}

/// The middle value (of an odd count; the upper middle of an even one).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn python() -> PathBuf {
    std::env::var_os("GLIDE_PYTHON").map_or_else(|| root().join(".venv/bin/python"), PathBuf::from)
}

/// The Python script's summary line (its stage figures are milliseconds), with the OpenCV
/// thread count it logged added as `cv2_threads`.
fn python_baseline(frames_file: &Path, model: &Path) -> Value {
    let py = python();
    if !py.is_file() {
        setup_missing(&format!("the Python interpreter {} is missing", py.display()));
    }
    let out = Command::new(&py)
        .arg(root().join("bench/python/detect_baseline.py"))
        .arg("--frames")
        .arg(frames_file)
        .args(["--width", &WIDTH.to_string(), "--height", &HEIGHT.to_string(), "--count", &RING.to_string()])
        .arg("--model")
        .arg(model)
        .args(["--threads", &THREADS.to_string(), "--score", "0.25", "--iou", "0.7", "--max-det", "300"])
        .args(["--warmup", &OFFLINE_WARMUP.to_string(), "--repeat", &OFFLINE_REPEAT.to_string()])
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", py.display()));
    let stderr = String::from_utf8_lossy(&out.stderr);
    for line in stderr.lines() {
        eprintln!("  {line}");
    }
    if !out.status.success() {
        setup_missing(&format!("bench/python/detect_baseline.py failed ({})", out.status));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
    let mut v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("the Python script printed {line:?}: {e}"));
    let cv2_threads = stderr
        .split("cv2_threads=")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse::<u32>().ok());
    v["cv2_threads"] = json!(cv2_threads);
    v
}

fn py_us(v: &Value, stage: &str, q: &str) -> f64 {
    v[stage][q].as_f64().unwrap_or(f64::NAN) * 1000.0
}

// ---------------------------------------------------------------------------------------

/// CPU time of the whole machine and of this process (with its waited-for children, the
/// Python script), from `/proc`: what other processes took meanwhile shows how noisy a span
/// was (on a 2-core machine a build beside the benchmark takes a core).
#[derive(Clone, Copy)]
struct CpuMeter {
    busy: u64,
    total: u64,
    own: u64,
}

impl CpuMeter {
    fn now() -> Option<Self> {
        let stat = std::fs::read_to_string("/proc/stat").ok()?;
        let cpu: Vec<u64> =
            stat.lines().next()?.split_whitespace().skip(1).take(8).map(|v| v.parse().unwrap_or(0)).collect();
        let [user, nice, system, idle, iowait, irq, softirq, steal] = cpu[..] else { return None };
        let busy = user + nice + system + irq + softirq + steal;
        let own_stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        // Fields after the command name: state is field 3, utime..cstime are 14..17.
        let rest: Vec<u64> =
            own_stat.rsplit(')').next()?.split_whitespace().skip(11).take(4).map(|v| v.parse().unwrap_or(0)).collect();
        Some(Self { busy, total: busy + idle + iowait, own: rest.iter().sum() })
    }

    /// The share of the machine's CPU capacity other processes used since `self` (0..1).
    fn others_since(self) -> Option<f64> {
        let now = Self::now()?;
        let total = now.total.checked_sub(self.total).filter(|&t| t > 0)? as f64;
        let others = (now.busy - self.busy).saturating_sub(now.own - self.own) as f64;
        Some(round3(others / total))
    }
}

fn load(model: &Path, threads: u32) -> Detector {
    let cfg =
        DetectionConfig { enabled: true, model: model.to_path_buf(), intra_threads: threads, ..Default::default() };
    let classes: BTreeMap<String, Label> = glide_detection::obstacle_classes();
    let mut d = Detector::load(&cfg, &classes).unwrap_or_else(|e| setup_missing(&e.to_string()));
    d.warm_up(WARMUP_RUNS).expect("warm-up");
    d
}

fn main() {
    let root = root();
    let models: Vec<(u32, PathBuf)> =
        [640u32, 320].into_iter().map(|s| (s, root.join(format!("models/yolo11n-{s}.onnx")))).collect();
    for (_, m) in &models {
        if !m.is_file() {
            setup_missing(&format!("the model {} is missing", m.display()));
        }
    }
    let probe = DetectionConfig { enabled: true, model: models[0].1.clone(), ..Default::default() };
    match glide_detection::engine::library_path(&probe) {
        Ok(p) if p.is_file() => {}
        Ok(p) => setup_missing(&format!("the ONNX Runtime library {} is missing", p.display())),
        Err(e) => setup_missing(&e.to_string()),
    }

    let whole_run = CpuMeter::now();
    let frames = synthetic_frames();
    let frames_file = FramesFile::write(&frames);
    let prefix = format!("glide/bench-{}/detection", std::process::id());
    let node = ShmNode::open("glide-bench-detection", Duration::from_millis(500)).expect("iceoryx2 node");
    let mut run = 0;
    let mut service = || {
        run += 1;
        (node.clone(), format!("{prefix}/{run}"))
    };

    let mut results = serde_json::Map::new();
    let mut model_info = serde_json::Map::new();
    let mut overhead_640 = (f64::NAN, f64::NAN);
    let (mut pre_post_ok, mut inference_ok) = (true, true);
    let mut pre_post_ratios = serde_json::Map::new();
    let mut inference_ratios = serde_json::Map::new();
    let mut skip_target = json!(null);
    let mut recorder_target = json!(null);
    let mut python_versions = json!(null);

    for (size, model) in &models {
        let key = format!("input_{size}");
        eprintln!("detection bench: model {} ({size} px)", model.display());
        let mut detector = load(model, THREADS);
        let m = detector.model();
        assert_eq!(m.input_size, *size, "{} is not a {size} px model", model.display());
        model_info.insert(
            size.to_string(),
            json!({
                "file": model.strip_prefix(&root).unwrap_or(model).display().to_string(),
                "sha256_12": m.sha256.get(..12).unwrap_or(""),
                "hash_id": format!("{:016x}", m.hash_id()),
                "classes": m.names.len(),
                "provider": detector.provider().as_str(),
            }),
        );

        // Same frames, same loop: ours, then the Python script, in turn `ROUNDS` times (a
        // noisy spell of the machine then weighs on both alike); each ratio is the median of
        // the rounds' ratios.
        let mut off = Offline::default();
        let (mut rounds, mut py_runs) = (Vec::new(), Vec::new());
        let (mut r_pp50, mut r_pp99, mut r_inf) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..ROUNDS {
            let meter = CpuMeter::now();
            let mut ours = Offline::default();
            ours.pass(&mut detector, &frames);
            let py = python_baseline(&frames_file.0, model);
            let (pre_post, inference) = (ours.pre_post(), ours.inference());
            r_pp50.push(py_us(&py, "pre_post_ms", "p50") / pre_post.quantile_us(0.5));
            r_pp99.push(py_us(&py, "pre_post_ms", "p99") / pre_post.quantile_us(0.99));
            r_inf.push(inference.quantile_us(0.5) / py_us(&py, "inference_ms", "p50"));
            rounds.push(json!({
                "ours_pre_post_us": { "p50": round3(pre_post.quantile_us(0.5)), "p99": round3(pre_post.quantile_us(0.99)) },
                "python_pre_post_us": { "p50": round3(py_us(&py, "pre_post_ms", "p50")), "p99": round3(py_us(&py, "pre_post_ms", "p99")) },
                "ours_inference_p50_us": round3(inference.quantile_us(0.5)),
                "python_inference_p50_us": round3(py_us(&py, "inference_ms", "p50")),
                "cpu_share_used_by_other_processes": meter.and_then(CpuMeter::others_since),
            }));
            off.absorb(ours);
            py_runs.push(py);
        }
        let py = &py_runs[0];
        python_versions = json!({
            "onnxruntime": py["onnxruntime"], "opencv": py["opencv"], "numpy": py["numpy"],
            "nms": py["nms"], "cv2_threads": py["cv2_threads"],
        });
        // The Python stages: each figure the median of the rounds', milliseconds.
        let mut py_stages = serde_json::Map::new();
        for stage in ["preprocess_ms", "inference_ms", "postprocess_ms", "pre_post_ms"] {
            let of =
                |q: &str| json!(median(py_runs.iter().map(|p| p[stage][q].as_f64().unwrap_or(f64::NAN)).collect()));
            py_stages.insert(stage.into(), json!({ "p50": of("p50"), "p99": of("p99"), "max": of("max") }));
        }
        py_stages
            .insert("frames".into(), json!(py_runs.iter().map(|p| p["frames"].as_u64().unwrap_or(0)).sum::<u64>()));
        py_stages.insert("detections_mean".into(), py["detections_mean"].clone());
        let (pp50, pp99, inf) = (median(r_pp50), median(r_pp99), median(r_inf));
        pre_post_ok &= pp50 >= PYTHON_SPEEDUP_TARGET && pp99 >= PYTHON_SPEEDUP_TARGET;
        inference_ok &= inf <= 1.0 + INFERENCE_TOLERANCE;
        pre_post_ratios.insert(size.to_string(), json!({ "p50": round3(pp50), "p99": round3(pp99) }));
        inference_ratios.insert(size.to_string(), json!(round3(inf)));

        // Live at 30 Hz: zero copy, then the copying baseline.
        let shm = live(&mut detector, THREADS, &frames, Transport::Shm, RATE_HZ, &service(), None);
        let copy = live(&mut detector, THREADS, &frames, Transport::Copy, RATE_HZ, &service(), None);
        let mut entry = json!({
            "live_shm": shm.json,
            "live_copy": copy.json,
            "transport_speedup_vs_copy": {
                "p50": round3(copy.transport.quantile_us(0.5) / shm.transport.quantile_us(0.5)),
                "p99": round3(copy.transport.quantile_us(0.99) / shm.transport.quantile_us(0.99)),
            },
            "offline": off.json(),
            "python": py_stages,
            "rounds": rounds,
            "python_pre_post_over_ours": { "p50": round3(pp50), "p99": round3(pp99) },
            "ours_inference_p50_over_python": round3(inf),
        });
        if *size == 640 {
            overhead_640 = (shm.overhead_p99_us, shm.overhead_excl_write_p99_us);
        }
        if *size == 320 {
            // 1 intra-op thread; 2 as well when 1 misses the 30 ms p99, and the better of the
            // two is judged. At 15 Hz too when that one skips frames at 30 Hz.
            let one_p99 = shm.processing_p99_us;
            let (mut threads, mut chosen) = (THREADS, shm);
            let mut two_p99 = json!(null);
            if one_p99 >= FRAME_BUDGET_US {
                let mut two = load(model, 2);
                let r = live(&mut two, 2, &frames, Transport::Shm, RATE_HZ, &service(), None);
                entry["live_shm_2_threads"] = r.json.clone();
                two_p99 = json!(round3(r.processing_p99_us));
                if r.processing_p99_us < chosen.processing_p99_us {
                    (threads, chosen) = (2, r);
                    detector = two;
                }
            }
            let mut slow = json!(null);
            if chosen.skipped > 0 {
                let r = live(&mut detector, threads, &frames, Transport::Shm, SLOW_RATE_HZ, &service(), None);
                entry["live_shm_15hz"] = r.json;
                slow = json!({ "skipped": r.skipped, "processing_p99_us": round3(r.processing_p99_us) });
            }
            skip_target = json!({
                "met": chosen.skipped == 0,
                "intra_threads": threads,
                "rate_hz": RATE_HZ,
                "skipped": chosen.skipped,
                "processing_p99_us": round3(chosen.processing_p99_us),
                "processing_p99_under_30ms": chosen.processing_p99_us < FRAME_BUDGET_US,
                "processing_p99_us_1_thread": round3(one_p99),
                "processing_p99_us_2_threads": two_p99,
                "ran_15hz": !slow.is_null(),
                "at_15hz": slow,
            });
            // The flight recorder on and off, interleaved, on the vehicle's own settings.
            let (mut on, mut off, mut runs) = (Vec::new(), Vec::new(), Vec::new());
            for (i, record) in [true, false].repeat(RECORDER_PAIRS).into_iter().enumerate() {
                let dir = tempfile::tempdir().expect("a recording directory");
                let rate = if chosen.skipped > 0 { SLOW_RATE_HZ } else { RATE_HZ };
                let r =
                    live(&mut detector, threads, &frames, Transport::Shm, rate, &service(), record.then(|| dir.path()));
                (if record { &mut on } else { &mut off }).push(r.path_p99_us);
                runs.push(
                    json!({ "run": i, "recorder": record, "path_p99_us": round3(r.path_p99_us), "live": r.json }),
                );
            }
            // The median run of each kind: one run's stall (the machine's, or either side's)
            // does not decide; every run is in `recorder_ab`.
            let (p_on, p_off) = (median(on), median(off));
            let allowed = (RECORDER_P99_SHARE * p_off).max(RECORDER_P99_US);
            recorder_target = json!({
                "met": (p_on - p_off).abs() <= allowed,
                "path_p99_us_recorder_on": round3(p_on),
                "path_p99_us_recorder_off": round3(p_off),
                "difference_us": round3(p_on - p_off),
                "allowed_us": round3(allowed),
            });
            entry["recorder_ab"] = json!(runs);
        }
        results.insert(key, entry);
    }

    results.insert("models".into(), Value::Object(model_info));
    results.insert(
        "config".into(),
        json!({
            "frame": [WIDTH, HEIGHT],
            "pixel_format": "rgb8",
            "ring_frames": RING,
            "live_s": LIVE.as_secs_f64(),
            "live_warmup_frames": LIVE_WARMUP_FRAMES,
            "offline_frames_per_round": RING * OFFLINE_REPEAT - OFFLINE_WARMUP,
            "rounds": ROUNDS,
            "intra_threads": THREADS,
            "link_capacity": LINK_CAPACITY,
            "cores": std::thread::available_parallelism().map_or(0, |n| n.get()),
            "onnxruntime_rust": glide_detection::engine::runtime_version(),
            "cpu_share_used_by_other_processes": whole_run.and_then(CpuMeter::others_since),
            "python": python_versions,
        }),
    );
    results.insert(
        "targets".into(),
        json!({
            "pipeline_overhead_p99_le_2ms_640": {
                "met": overhead_640.0 <= OVERHEAD_TARGET_US,
                "p99_us": round3(overhead_640.0),
                "limit_us": OVERHEAD_TARGET_US,
                "met_excl_frame_write": overhead_640.1 <= OVERHEAD_TARGET_US,
                "p99_us_excl_frame_write": round3(overhead_640.1),
            },
            "pre_post_5x_python": {
                "met": pre_post_ok,
                "min": PYTHON_SPEEDUP_TARGET,
                "ratios": pre_post_ratios,
            },
            "inference_within_5pct_of_python": {
                "met": inference_ok,
                "max": 1.0 + INFERENCE_TOLERANCE,
                "ours_p50_over_python_p50": inference_ratios,
            },
            "no_skips_320_30hz": skip_target,
            "recorder_moves_path_p99_le_max_5pct_0_2ms": recorder_target,
        }),
    );
    drop(frames_file);
    print_summary("detection", Value::Object(results));
}
