//! Arbitrary bytes as a `nav_msgs/msg/Odometry` CDR payload: decoded, converted, counted.
//! Nothing may panic, every payload is counted once, every fix is finite, and a payload
//! that decodes re-encodes to a payload that decodes to the same message.

#![no_main]

use glide_pose::ros::cdr::{decode_odometry, encode_odometry, ByteOrder};
use glide_pose::ros::RosOdometryCore;
use glide_pose::FrameOffset;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut core = RosOdometryCore::new(FrameOffset { east_m: 10.0, north_m: -5.0, up_m: 1.0, yaw_deg: 33.0 });
    if let Ok(f) = core.on_payload(data, 1_700_000_000_000_000, 1_000_000) {
        assert!(f.pose.is_finite() && f.z_m.is_finite(), "{f:?}");
    }
    let c = core.counts();
    assert_eq!(c.payloads, 1);
    assert_eq!(c.fixes + c.rejected(), 1);
    if let Ok(m) = decode_odometry(data) {
        for order in [ByteOrder::Little, ByteOrder::Big] {
            assert_eq!(decode_odometry(&encode_odometry(&m, order)).as_ref(), Ok(&m));
        }
    }
});
