#![no_main]
//! Datagrams on the LiDAR's port: parsing never panics, whatever the bytes, and a packet
//! that parses decodes, assembles and rasterises without panicking either.

use glide_lidar::{Calibration, LidarConfig, LidarPipeline};
use glide_messages::Pose2;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut pipeline = LidarPipeline::new(Calibration::vlp32c(), LidarConfig::default().settings(0.5));
    pipeline.on_pose(0, Pose2::new(0.0, 0.0, 0.0));
    // The input as a stream of datagrams of the real length, then whole as one datagram.
    for (i, chunk) in data.chunks(glide_lidar::packet::PACKET_LEN).enumerate() {
        let _ = pipeline.on_packet(chunk, i as u64 * 663);
    }
    let _ = pipeline.on_packet(data, 1_000_000);
});
