//! The folder source in a supervision tree, publishing into a real iceoryx2 camera service
//! that this test subscribes to: every readable file arrives once, in name order, with
//! increasing frame ids, capture times from this host's CLOCK_MONOTONIC, its own size and
//! exactly its pixels; an unreadable file is counted and passed over. A source that cannot
//! be opened (an empty folder, another publisher holding the service) is the alarm
//! `camera/unavailable`, retried until it can.

#![cfg(feature = "shell")]

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use glide_camera::actor::{child, CameraArgs, CameraCounters, CHILD_NAME, UNAVAILABLE_ALARM};
use glide_camera::clock::monotonic_ns;
use glide_camera::{CameraSourceConfig, FolderConfig, SourceKind};
use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ImageSubscriber, ShmConfig, ShmNode, SliceServiceConfig};
use glide_runtime::supervisor::{
    Backoff, Hardware, RestartIntensity, SafeStateSet, Strategy, SupervisionTree, SupervisorSpec, TreeStatus,
};

/// Liveness bound on a loaded 2-core machine, not a speed claim.
const DEADLINE: Duration = Duration::from_secs(20);

/// A camera service under a prefix no other test or run uses, sized for small frames and
/// queueing every frame of a short replay.
fn unique_shm(test: &str) -> ShmConfig {
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos();
    ShmConfig {
        prefix: format!("glide/test-camera-{test}-{}-{nanos}/uav-search", std::process::id()),
        camera: SliceServiceConfig {
            max_payload_bytes: 64 * 64 * 3,
            subscriber_buffer: 8,
            ..SliceServiceConfig::camera_frames()
        },
        ..ShmConfig::default()
    }
}

fn node(name: &str) -> ShmNode {
    ShmNode::open(&format!("glide-test-{name}-{}", std::process::id()), Duration::from_millis(500)).unwrap()
}

/// A tree holding only the camera.
fn tree(dir: &Path, looping: bool, shm: &ShmConfig, counters: &CameraCounters) -> SupervisionTree {
    let source = CameraSourceConfig {
        kind: SourceKind::Folder,
        retry_s: 0.2,
        folder: FolderConfig { path: dir.to_owned(), rate_hz: 20.0, looping },
        ..CameraSourceConfig::default()
    };
    let args = CameraArgs {
        source,
        shm: shm.clone(),
        node_name: format!("glide-test-camera-{}", std::process::id()),
        counters: counters.clone(),
    };
    let spec = SupervisorSpec::new(Strategy::OneForOne)
        .with_backoff(Backoff::NONE)
        .with_intensity(RestartIntensity { max_restarts: 5, period: Duration::from_secs(60) })
        .child(child(args));
    SupervisionTree::new("uav-search", spec, Arc::new(SafeStateSet::new(Vec::new())), Hardware::Real).unwrap()
}

/// Wait until the tree's status satisfies `pred`.
async fn until(tree: &SupervisionTree, what: &str, pred: impl Fn(&TreeStatus) -> bool) -> TreeStatus {
    let end = Instant::now() + DEADLINE;
    loop {
        let s = tree.status();
        if pred(&s) {
            return s;
        }
        assert!(Instant::now() < end, "{what}: not within {DEADLINE:?}; status: {s:#?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn panel_state(s: &TreeStatus) -> Option<&str> {
    s.panels.get(CHILD_NAME)?.get("state")?.as_str()
}

/// A received frame, copied out of shared memory.
struct Frame {
    header: ImageHeader,
    pixels: Vec<u8>,
}

/// Receive `n` frames on a blocking thread (the subscriber's wait blocks).
async fn receive(subscriber: ImageSubscriber, n: usize) -> (ImageSubscriber, Vec<Frame>) {
    tokio::task::spawn_blocking(move || {
        let frames = (0..n)
            .map(|i| {
                let s = subscriber.receive_timeout(DEADLINE).unwrap_or_else(|e| panic!("frame {i}: {e}"));
                Frame { header: *s.header(), pixels: s.payload().to_vec() }
            })
            .collect();
        (subscriber, frames)
    })
    .await
    .unwrap()
}

fn gradient(width: u32, height: u32, seed: u8) -> image::RgbImage {
    image::RgbImage::from_fn(width, height, |x, y| {
        image::Rgb([(x * 4) as u8 ^ seed, (y * 5) as u8, seed.wrapping_add((x + y) as u8)])
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_folders_images_arrive_in_order_with_their_pixels() {
    let dir = tempfile::tempdir().unwrap();
    // Three readable files of three sizes (and layouts), one that is not an image.
    let a = gradient(64, 48, 3);
    a.save(dir.path().join("a.png")).unwrap();
    std::fs::write(dir.path().join("b-broken.png"), b"not a PNG").unwrap();
    let c = image::RgbaImage::from_fn(33, 17, |x, y| image::Rgba([x as u8 * 7, y as u8 * 9, 200, (x + y) as u8]));
    c.save(dir.path().join("c.png")).unwrap();
    gradient(40, 30, 99).save(dir.path().join("d.jpg")).unwrap();
    // What each must look like: the PNGs exactly (alpha dropped), the JPEG as decoded.
    let c_rgb: Vec<u8> = c.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let d_rgb = image::open(dir.path().join("d.jpg")).unwrap().to_rgb8().into_raw();
    let expected = [(64, 48, a.into_raw()), (33, 17, c_rgb), (40, 30, d_rgb)];

    let shm = unique_shm("order");
    let subscriber = ImageSubscriber::camera(&node("order-sub"), &shm).unwrap();
    let counters = CameraCounters::default();
    let tree = tree(dir.path(), false, &shm, &counters);
    let started_ns = monotonic_ns();
    tree.start().await.unwrap();
    let (subscriber, frames) = receive(subscriber, 3).await;
    let received_ns = monotonic_ns();

    for (i, (f, (width, height, pixels))) in frames.iter().zip(&expected).enumerate() {
        let h = f.header;
        assert_eq!(h.frame_id, i as u64 + 1, "frame ids count from 1 without gaps");
        assert_eq!((h.width, h.height, h.stride), (*width, *height, width * 3), "frame {}", h.frame_id);
        assert_eq!(h.pixel_format, PixelFormat::Rgb8 as u32);
        assert!(&f.pixels == pixels, "frame {} differs from its file", h.frame_id);
        assert!((started_ns..=received_ns).contains(&h.capture_time_ns), "frame {}: {h:?}", h.frame_id);
    }
    assert!(frames.windows(2).all(|w| w[0].header.capture_time_ns < w[1].header.capture_time_ns));
    // At 20 Hz: consecutive frames are about 50 ms apart (a floor, not a speed claim).
    assert!(frames.windows(2).all(|w| w[1].header.capture_time_ns - w[0].header.capture_time_ns >= 45_000_000));

    let s = until(&tree, "the replay finishes", |s| panel_state(s) == Some("finished")).await;
    assert!(subscriber.try_receive().unwrap().is_none(), "nothing after the last file");
    let camera = s.actors.iter().find(|a| a.path == "uav-search/camera").unwrap();
    assert_eq!(camera.counters["frames"], 3);
    assert_eq!(camera.counters["skipped"], 1, "the broken file");
    assert_eq!(camera.counters["errors"], 0);
    assert_eq!(camera.restarts, 0);
    assert!(s.alarms.is_empty(), "{:?}", s.alarms);
    tree.shutdown().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_source_that_cannot_open_is_an_alarm_until_it_can() {
    let dir = tempfile::tempdir().unwrap();
    let shm = unique_shm("retry");
    let subscriber = ImageSubscriber::camera(&node("retry-sub"), &shm).unwrap();
    // Another process publishes on the service (it admits one publisher), and the folder
    // is empty: the first cause the camera meets is the folder.
    let squatter = ImagePublisher::camera(&node("retry-squatter"), &shm).unwrap();
    let counters = CameraCounters::default();
    let tree = tree(dir.path(), true, &shm, &counters);
    tree.start().await.unwrap();
    let alarm = |s: &TreeStatus| s.alarms.iter().find(|a| a.key == UNAVAILABLE_ALARM).map(|a| a.message.clone());
    let s = until(&tree, "the empty folder's alarm", |s| alarm(s).is_some_and(|m| m.contains("holds no PNG"))).await;
    assert_eq!(panel_state(&s), Some("unavailable"));

    gradient(16, 16, 1).save(dir.path().join("only.png")).unwrap();
    until(&tree, "the service's alarm", |s| {
        alarm(s).is_some_and(|m| m.contains("camera service") && m.contains("ExceedsMaxSupportedPublishers"))
    })
    .await;

    drop(squatter);
    let (_subscriber, frames) = receive(subscriber, 2).await;
    assert_eq!((frames[0].header.width, frames[0].header.height), (16, 16));
    assert!(frames[0].header.frame_id < frames[1].header.frame_id, "looping: the same file again, a new id");
    let s = until(&tree, "the alarm clears", |s| alarm(s).is_none()).await;
    assert_eq!(panel_state(&s), Some("running"));
    let camera = s.actors.iter().find(|a| a.path == "uav-search/camera").unwrap();
    assert_eq!(camera.restarts, 0, "unavailability is retried by the actor, not by restarts");
    tree.shutdown().await.unwrap();
}
