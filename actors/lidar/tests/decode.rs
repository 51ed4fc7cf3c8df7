//! The Rust encoder against the decoder: round trip, dual returns, motion compensation,
//! refusals counted by reason, and no panic on any input.

mod common;

use glide_lidar::deskew::{deskew, place_all};
use glide_lidar::encode::{Encoder, Scene, SensorPose, Wall};
use glide_lidar::packet::{DataPacket, PacketErrorKind, ReturnKind, ReturnMode, BLOCKS, CHANNELS, PACKET_LEN};
use glide_lidar::points::{packet_points, SensorPoint};
use glide_lidar::{Calibration, LidarConfig, LidarPipeline, Mount, PoseHistory};
use glide_messages::{Point2, Pose2};
use proptest::prelude::*;

/// A wall across the way 6 m east of the origin and flat ground.
fn front_wall(x: f64) -> Scene {
    Scene {
        walls: vec![Wall { a: Point2::new(x, -4.0), b: Point2::new(x, 4.0), height_m: 2.0 }],
        boxes: vec![],
        ground: true,
    }
}

fn decode(packets: &[[u8; PACKET_LEN]], start_us: f64) -> Vec<SensorPoint> {
    let cal = Calibration::vlp32c();
    let mut out = Vec::new();
    for (i, b) in packets.iter().enumerate() {
        let p = DataPacket::parse(b).unwrap();
        // The timestamps carry whole microseconds; the packet index keeps the fraction.
        packet_points(&p, &cal, start_us + i as f64 * 12.0 * 55.296, &mut out);
    }
    out
}

#[test]
fn encoder_to_decoder_round_trips_within_the_quantisation() {
    let pose = SensorPose { x: 0.0, y: 0.0, z: 1.8, yaw_rad: 0.0 };
    let enc = Encoder::vlp32c();
    let packets = enc.encode_revolution(&front_wall(6.0), pose, 0.0);
    assert_eq!(packets.len(), 152, "151 packets a turn at 10 Hz, and the one that wraps");
    let points = decode(&packets, 0.0);
    let (mut wall, mut ground) = (0, 0);
    for p in &points {
        // The sensor stands at the origin facing east: sensor x is east, z + 1.8 is height.
        let height = p.z + 1.8;
        if height.abs() < 0.004 {
            ground += 1;
        } else {
            assert!((p.x - 6.0).abs() <= 0.004 && p.y.abs() <= 4.004 && height <= 2.004, "{p:?} is on no surface");
            wall += 1;
        }
    }
    assert!(wall > 500 && ground > 10_000, "{wall} wall, {ground} ground points");
    // Bytes survive parsing unchanged.
    for b in &packets {
        assert_eq!(&DataPacket::parse(b).unwrap().to_bytes(), b);
    }
}

#[test]
fn dual_return_blocks_pair_up_and_duplicates_are_kept_once() {
    let mut enc = Encoder::vlp32c();
    enc.return_mode = ReturnMode::Dual;
    let pose = SensorPose { x: 0.0, y: 0.0, z: 1.8, yaw_rad: 0.0 };
    let mut packets = enc.encode(&front_wall(6.0), |_| pose, 0.0, 0.0, 4);
    let cal = Calibration::vlp32c();
    let single: Vec<SensorPoint> = decode(&packets, 0.0);
    assert!(single.iter().all(|p| p.kind == ReturnKind::Last), "one surface: reported once, as the last return");
    // Give block 3 (the strongest of sequence 1) a different, nearer return on every channel.
    let mut p = DataPacket::parse(&packets[0]).unwrap();
    assert_eq!(p.blocks[2].azimuth, p.blocks[3].azimuth);
    for m in p.blocks[3].channels.iter_mut() {
        m.distance = 500; // 2 m
        m.reflectivity = 200;
    }
    packets[0] = p.to_bytes();
    let p = DataPacket::parse(&packets[0]).unwrap();
    let mut out = Vec::new();
    packet_points(&p, &cal, 0.0, &mut out);
    let strongest: Vec<&SensorPoint> = out.iter().filter(|q| q.kind == ReturnKind::Strongest).collect();
    assert_eq!(strongest.len(), CHANNELS);
    for s in strongest {
        assert!((s.range_m - 2.0).abs() < 1e-9 && s.intensity == 200);
        // Same firing instant as its last-return twin in block 2.
        assert!((s.time_us - (55.296 + 2.304 * f64::from(s.laser / 2))).abs() < 1e-9);
    }
    assert_eq!(DataPacket::parse(&packets[1]).unwrap().firings().filter(|f| f.block == BLOCKS - 1).count(), CHANNELS);
}

#[test]
fn deskew_straightens_a_wall_seen_from_a_moving_vehicle() {
    let speed = 5.0; // m/s east
    let start = 1_000_000.0;
    let enc = Encoder::vlp32c();
    let at = |t_us: f64| SensorPose { x: speed * t_us / 1e6, y: 0.0, z: 1.8, yaw_rad: 0.0 };
    // The turn starts facing the wall: its right half is seen first, its left half last.
    let packets = enc.encode(&front_wall(8.0), at, start, 0.0, enc.packets_per_revolution());
    let points = decode(&packets, start);
    let mut history = PoseHistory::default();
    for k in 0..=12 {
        let t = start + f64::from(k) * 10_000.0;
        history.push(t as u64, Pose2::new(speed * (t - start) / 1e6, 0.0, 0.0));
    }
    let mount = Mount { z_m: 1.8, ..Default::default() };
    let wall_xs = |pts: &[glide_lidar::EnuPoint]| -> Vec<f64> {
        pts.iter().filter(|p| p.z > 0.2 && p.x > 5.0).map(|p| p.x).collect()
    };
    let spread = |xs: &[f64]| xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min);
    let compensated = wall_xs(&deskew(&points, &history, &mount).unwrap());
    let end = points.last().unwrap().time_us;
    let skewed = wall_xs(&place_all(&points, history.at(end).unwrap(), &mount));
    assert!(compensated.len() > 300, "{}", compensated.len());
    assert!(spread(&compensated) < 0.02, "compensated wall spreads {} m", spread(&compensated));
    assert!(compensated.iter().all(|x| (x - 8.0).abs() < 0.01));
    assert!(spread(&skewed) > 0.3, "uncompensated wall spreads only {} m", spread(&skewed));
}

#[test]
fn bad_packets_are_counted_by_reason() {
    let mut pipeline = LidarPipeline::new(Calibration::vlp32c(), LidarConfig::default().settings(0.5));
    let good = Encoder::vlp32c().encode(
        &front_wall(6.0),
        |_| SensorPose { x: 0.0, y: 0.0, z: 1.8, yaw_rad: 0.0 },
        0.0,
        0.0,
        1,
    )[0];
    let mut bad_flag = good;
    bad_flag[500] = 0;
    let mut bad_product = good;
    bad_product[1205] = 0x22;
    let mut bad_mode = good;
    bad_mode[1204] = 0;
    let inputs: [&[u8]; 6] = [&good, &good[..100], &[], &bad_flag, &bad_product, &bad_mode];
    for b in inputs {
        let _ = pipeline.on_packet(b, 10);
    }
    let c = pipeline.counters();
    assert_eq!(c.packets, 6);
    assert_eq!(c.bad(PacketErrorKind::WrongLength), 2);
    assert_eq!(c.bad(PacketErrorKind::BadFlag), 1);
    assert_eq!(c.bad(PacketErrorKind::UnknownProduct), 1);
    assert_eq!(c.bad(PacketErrorKind::UnknownReturnMode), 1);
    assert_eq!(c.bad_total(), 5);
}

fn feed(bytes: &[u8]) {
    let mut pipeline = LidarPipeline::new(Calibration::vlp32c(), LidarConfig::default().settings(0.5));
    pipeline.on_pose(0, Pose2::new(0.0, 0.0, 0.0));
    for i in 0..3u64 {
        let _ = pipeline.on_packet(bytes, i * 700);
    }
    if let Ok(p) = DataPacket::parse(bytes) {
        let mut out = Vec::new();
        packet_points(&p, &Calibration::vlp32c(), 0.0, &mut out);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..1400)) {
        feed(&bytes);
    }

    #[test]
    fn arbitrary_packets_with_a_valid_frame_never_panic(
        mut bytes in proptest::collection::vec(any::<u8>(), PACKET_LEN),
        mode in 0x37u8..=0x39,
    ) {
        for b in 0..BLOCKS {
            bytes[100 * b] = 0xFF;
            bytes[100 * b + 1] = 0xEE;
            let az = u16::from_le_bytes([bytes[100 * b + 2], bytes[100 * b + 3]]) % 36_000;
            bytes[100 * b + 2..100 * b + 4].copy_from_slice(&az.to_le_bytes());
        }
        if mode == 0x39 {
            for b in (0..BLOCKS).step_by(2) {
                let (x, y) = (bytes[100 * b + 2], bytes[100 * b + 3]);
                bytes[100 * (b + 1) + 2] = x;
                bytes[100 * (b + 1) + 3] = y;
            }
        }
        bytes[1203] %= 0xD6; // below an hour
        bytes[1204] = mode;
        bytes[1205] = 0x28;
        prop_assert!(DataPacket::parse(&bytes).is_ok());
        feed(&bytes);
    }
}
