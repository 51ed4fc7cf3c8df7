//! A consumer that wants only the newest frame (the detector) takes it without ever holding
//! two samples — the camera service lets a subscriber hold one — and learns how many it
//! skipped; a malformed sample among them is dropped and reported, never returned.

mod support;

use std::time::Duration;

use glide_messages::shm::{ImageHeader, PixelFormat};
use glide_runtime::shm::{ImagePublisher, ImageSubscriber, ShmNode};
use support::shm::*;

fn header(id: u64) -> ImageHeader {
    ImageHeader {
        frame_id: id,
        width: 4,
        height: 2,
        stride: 12,
        pixel_format: PixelFormat::Rgb8 as u32,
        ..Default::default()
    }
}

#[test]
fn the_newest_of_a_full_queue_comes_out_alone() {
    let prefix = unique_prefix("newest");
    let mut cfg = config(&prefix);
    cfg.camera.subscriber_buffer = 4;
    cfg.camera.subscriber_max_borrowed = 1;
    cfg.camera.max_payload_bytes = 64;
    let node = ShmNode::open("glide-test-newest", Duration::from_millis(500)).unwrap();
    let sub = ImageSubscriber::camera(&node, &cfg).unwrap();
    let publisher = ImagePublisher::camera(&node, &cfg).unwrap();
    assert!(sub.try_receive_newest().unwrap().0.is_none());
    for id in 1..=3 {
        publisher.publish_copy(header(id), &[id as u8; 24]).unwrap();
    }
    let (newest, skipped) = sub.try_receive_newest().unwrap();
    let newest = newest.expect("a frame was queued");
    assert_eq!((newest.header().frame_id, skipped), (3, 2));
    assert_eq!(newest.payload(), &[3u8; 24]);
    drop(newest);
    assert!(!sub.has_samples().unwrap());
    // One more after the held one was released.
    publisher.publish_copy(header(4), &[4; 24]).unwrap();
    assert_eq!(sub.try_receive_newest().unwrap().0.unwrap().header().frame_id, 4);
}
