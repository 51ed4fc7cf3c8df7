//! A 6 MB camera frame crosses from a publisher process to a subscriber process without
//! being copied: the subscriber reads it inside the same /dev/shm object the publisher wrote.

mod support;

use std::io::{BufReader, Write};
use std::time::Duration;

use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{mapping, ImagePublisher, ImageSubscriber, ShmNode};
use support::shm::*;

const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;
const FRAME_ID: u64 = 42;
// Liveness bound for a real process on a loaded 2-core machine, not a speed claim.
const DEADLINE: Duration = Duration::from_secs(60);

/// The publisher process: loans a 6 MB frame, writes the pattern into shared memory, sends,
/// prints the /dev/shm object it wrote into, and stays alive until the parent says done.
#[test]
#[ignore = "helper process, run by cross_process_frame_is_not_copied"]
fn helper_image_publisher() {
    if std::env::var(ROLE_ENV).as_deref() != Ok("image-publisher") {
        return;
    }
    let cfg = config(&std::env::var(PREFIX_ENV).unwrap());
    let node = ShmNode::open("glide-test-publisher", Duration::from_millis(500)).unwrap();
    let publisher = ImagePublisher::camera(&node, &cfg).unwrap();
    let header = ImageHeader {
        frame_id: FRAME_ID,
        capture_time_ns: 7,
        width: WIDTH,
        height: HEIGHT,
        stride: WIDTH * 3,
        pixel_format: PixelFormat::Rgb8 as u32,
    };
    let mut loan = publisher.loan(header, header.payload_len()).unwrap();
    let segment = mapping::mapping_of(loan.payload_mut().as_ptr().cast()).unwrap();
    for (i, b) in loan.payload_mut().iter_mut().enumerate() {
        b.write(pattern(FRAME_ID, i));
    }
    // SAFETY: every byte was written above.
    let delivered = unsafe { loan.assume_written() }.send().unwrap();
    println!("SEGMENT {} {delivered}", segment.path.unwrap().display());
    std::io::stdout().flush().unwrap();
    let mut line = String::new();
    std::io::stdin().read_line(&mut line).unwrap();
}

#[test]
fn cross_process_frame_is_not_copied() {
    let prefix = unique_prefix("cross");
    let cfg = config(&prefix);
    let node = ShmNode::open("glide-test-subscriber", Duration::from_millis(500)).unwrap();
    // Subscribe first: there is no history, so the publisher must find us connected.
    let subscriber = ImageSubscriber::camera(&node, &cfg).unwrap();
    let mut child = spawn_helper("helper_image_publisher", "image-publisher", &prefix);

    let frame = subscriber.receive_timeout(DEADLINE).expect("the frame from the publisher process");
    // Keep the reader (the pipe) open until the helper exits: libtest still writes to it.
    let mut helper_out = BufReader::new(child.stdout.take().unwrap());
    let line = read_marker(&mut helper_out, "SEGMENT ");
    let mut words = line.split_whitespace();
    let publisher_segment = words.next().unwrap().to_owned();
    assert_eq!(words.next(), Some("1"), "delivered to exactly one subscriber");

    let h = *frame.header();
    assert_eq!((h.frame_id, h.width, h.height, h.stride), (FRAME_ID, WIDTH, HEIGHT, WIDTH * 3));
    let pixels = frame.payload();
    assert_eq!(pixels.len(), 1920 * 1080 * 3);
    assert!(pixels.iter().enumerate().all(|(i, &b)| b == pattern(FRAME_ID, i)), "pixels differ");

    // Zero copy: the bytes we read lie in a shared-memory mapping of this process, and it
    // maps the very object the publisher process wrote its loan into.
    let ours = mapping::mapping_of(pixels.as_ptr()).expect("payload pointer in a mapping");
    assert!(ours.is_shared_memory(), "payload is in {ours:?}, not in /dev/shm");
    assert_eq!(ours.path.unwrap().to_str().unwrap(), publisher_segment);
    let end = pixels.as_ptr() as usize + pixels.len();
    assert!(end <= ours.end, "the whole frame lies inside the mapping");

    drop(frame);
    writeln!(child.stdin.take().unwrap(), "done").unwrap();
    assert!(child.wait().unwrap().success());
}
