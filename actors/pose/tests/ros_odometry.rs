//! The ros-odometry core against fixtures it did not write: `scripts/make-odometry-fixture`
//! lays out one `nav_msgs/msg/Odometry` with Python's `struct.pack` in both byte orders and
//! computes the fleet-frame fix it must give; and properties: no input panics the decoder,
//! and encoding then decoding gives back the message.

use std::path::PathBuf;

use glide_pose::ros::cdr::{decode_odometry, encode_odometry, ByteOrder, CdrError};
use glide_pose::ros::convert::odometry_to_fix;
use glide_pose::ros::{Odometry, RosOdometryCore, Stamp};
use glide_pose::{FixQuality, FrameOffset};
use proptest::prelude::*;
use serde_json::Value;

fn fixture(name: &str) -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn expected() -> Value {
    serde_json::from_slice(&fixture("odometry.expected.json")).unwrap()
}

fn f64s<const N: usize>(v: &Value) -> [f64; N] {
    let a: Vec<f64> = v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    a.try_into().unwrap()
}

fn expected_message(e: &Value) -> Odometry {
    let m = &e["message"];
    Odometry {
        stamp: Stamp { sec: m["sec"].as_i64().unwrap() as i32, nanosec: m["nanosec"].as_u64().unwrap() as u32 },
        frame_id: m["frame_id"].as_str().unwrap().into(),
        child_frame_id: m["child_frame_id"].as_str().unwrap().into(),
        position: f64s(&m["position"]),
        orientation: f64s(&m["orientation"]),
        pose_covariance: f64s(&m["pose_covariance"]),
        linear: f64s(&m["linear"]),
        angular: f64s(&m["angular"]),
        twist_covariance: f64s(&m["twist_covariance"]),
    }
}

#[test]
fn both_fixtures_decode_to_the_scripts_message() {
    let e = expected();
    let want = expected_message(&e);
    for name in ["odometry-le.cdr", "odometry-be.cdr"] {
        assert_eq!(decode_odometry(&fixture(name)).as_ref(), Ok(&want), "{name}");
    }
    // Our encoder writes the same bytes as the script.
    assert_eq!(encode_odometry(&want, ByteOrder::Little), fixture("odometry-le.cdr"));
    assert_eq!(encode_odometry(&want, ByteOrder::Big), fixture("odometry-be.cdr"));
}

#[test]
fn truncated_fixtures_are_errors_never_panics() {
    for name in ["odometry-le.cdr", "odometry-be.cdr"] {
        let b = fixture(name);
        for n in 0..b.len() {
            assert!(matches!(decode_odometry(&b[..n]), Err(CdrError::Truncated { .. })), "{name} cut at {n}");
        }
    }
}

#[test]
fn the_fixture_converts_to_the_scripts_fix() {
    let e = expected();
    let o = &e["frame_offset"];
    let offset = FrameOffset {
        east_m: o["east_m"].as_f64().unwrap(),
        north_m: o["north_m"].as_f64().unwrap(),
        up_m: o["up_m"].as_f64().unwrap(),
        yaw_deg: o["yaw_deg"].as_f64().unwrap(),
    };
    let want = &e["fix"];
    let stamp = want["stamp_unix_us"].as_i64().unwrap();
    // Received 0.2 s after its stamp, at 50 s of the vehicle clock.
    let m = decode_odometry(&fixture("odometry-be.cdr")).unwrap();
    let f = odometry_to_fix(&m, &offset, stamp + 200_000, 50_000_000).unwrap();
    let near = |a: f64, key: &str| (a - want[key].as_f64().unwrap()).abs() < 1e-9;
    assert!(near(f.pose.x, "x") && near(f.pose.y, "y") && near(f.z_m, "z"), "{f:?}");
    assert!(near(f.pose.heading_rad, "heading_rad"), "{f:?}");
    assert!(near(f.speed_mps.unwrap(), "speed_mps"));
    assert!(near(f.position_sigma_m.unwrap(), "position_sigma_m"));
    assert_eq!(f.time_us, 49_800_000);
    assert_eq!(f.quality, FixQuality::DeadReckoning);
    // The same through the core.
    let mut core = RosOdometryCore::new(offset);
    assert_eq!(core.on_payload(&fixture("odometry-le.cdr"), stamp + 200_000, 50_000_000), Ok(f));
}

fn finite() -> impl Strategy<Value = f64> {
    -1e6f64..1e6
}

fn frame() -> impl Strategy<Value = String> {
    "[a-z_/]{0,40}"
}

fn message() -> impl Strategy<Value = Odometry> {
    (
        (any::<i32>(), 0u32..1_000_000_000, frame(), frame()),
        (proptest::array::uniform3(finite()), proptest::array::uniform4(finite())),
        (proptest::collection::vec(finite(), 36), proptest::collection::vec(finite(), 36)),
        (proptest::array::uniform3(finite()), proptest::array::uniform3(finite())),
    )
        .prop_map(
            |((sec, nanosec, frame_id, child_frame_id), (position, orientation), (pc, tc), (linear, angular))| {
                Odometry {
                    stamp: Stamp { sec, nanosec },
                    frame_id,
                    child_frame_id,
                    position,
                    orientation,
                    pose_covariance: pc.try_into().unwrap(),
                    linear,
                    angular,
                    twist_covariance: tc.try_into().unwrap(),
                }
            },
        )
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..900)) {
        let _ = decode_odometry(&bytes);
        // With a valid header, the decoder reads into the body.
        let mut le = vec![0, 1, 0, 0];
        le.extend(&bytes);
        let _ = decode_odometry(&le);
        let mut core = RosOdometryCore::new(FrameOffset::default());
        if let Ok(f) = core.on_payload(&le, 0, 0) {
            prop_assert!(f.pose.is_finite() && f.z_m.is_finite());
        }
    }

    #[test]
    fn encode_then_decode_round_trips(m in message(), big in any::<bool>(), pad in 0usize..8) {
        let order = if big { ByteOrder::Big } else { ByteOrder::Little };
        let mut b = encode_odometry(&m, order);
        // Trailing padding is ignored.
        b.extend(std::iter::repeat_n(0u8, pad));
        prop_assert_eq!(decode_odometry(&b), Ok(m));
    }

    #[test]
    fn a_corrupted_byte_is_an_error_or_a_message_never_a_panic(
        m in message(), at in any::<prop::sample::Index>(), byte in any::<u8>(),
    ) {
        let mut b = encode_odometry(&m, ByteOrder::Little);
        let i = at.index(b.len());
        b[i] = byte;
        if let Ok(d) = decode_odometry(&b) {
            prop_assert!(d.position.iter().chain(&d.orientation).all(|v| v.is_finite()));
        }
    }
}
