//! The independent Python encoder's packets (`scripts/make-lidar-fixture`, written from the
//! VLP-32C manual) decode to its exact hit points, and the window built from them matches
//! its scene.

mod common;

use common::{crosses, fixture, segment_distance};
use glide_lidar::encode::Encoder;
use glide_lidar::packet::{DataPacket, BLOCKS, CHANNELS};
use glide_lidar::points::firing_point;
use glide_lidar::{Calibration, LidarConfig, LidarPipeline};
use glide_messages::grid::CellState;

#[test]
fn the_fixture_decodes_to_the_expected_points_within_2_cm() {
    let f = fixture();
    let cal = Calibration::vlp32c();
    let samples = f.scene["expected_points"].as_array().unwrap();
    assert!(samples.len() > 200, "{} samples", samples.len());
    let mut worst: f64 = 0.0;
    for s in samples {
        let idx = |k: &str| s[k].as_u64().unwrap() as usize;
        let packet = DataPacket::parse(&f.packets[idx("packet")]).unwrap();
        let firing = packet.firing(idx("block"), idx("channel"));
        let p = firing_point(&firing, &cal, 0.0).expect("a return");
        let e = |k: &str| s[k].as_f64().unwrap();
        let err = (p.x - e("x")).hypot(p.y - e("y")).hypot(p.z - e("z"));
        if p.range_m < 10.0 {
            worst = worst.max(err);
        }
        assert!(err < 0.02, "packet {} block {} channel {}: {err} m off", idx("packet"), idx("block"), idx("channel"));
    }
    // Within 10 m the quantisation (2 mm) and the 0.01° block azimuth (under 2 mm) bound
    // the error; far ground returns reach 1 cm from the azimuth step alone.
    assert!(worst < 0.005, "worst within 10 m: {worst} m");
}

#[test]
fn the_rust_encoder_writes_the_same_packets_as_the_python_one() {
    let f = fixture();
    let ours = Encoder::vlp32c().encode(&f.rust_scene(), |_| f.sensor(), f.start_us(), 0.0, f.packets.len());
    let mut off_by_one = 0;
    for (p, (a, b)) in ours.iter().zip(&f.packets).enumerate() {
        let (a, b) = (DataPacket::parse(a).unwrap(), DataPacket::parse(b).unwrap());
        assert_eq!(a.timestamp_us, b.timestamp_us, "packet {p}");
        for blk in 0..BLOCKS {
            assert_eq!(a.blocks[blk].azimuth, b.blocks[blk].azimuth, "packet {p} block {blk}");
            for c in 0..CHANNELS {
                let (x, y) = (a.blocks[blk].channels[c], b.blocks[blk].channels[c]);
                let d = (i32::from(x.distance) - i32::from(y.distance)).abs();
                assert!(d <= 1, "packet {p} block {blk} channel {c}: {} vs {}", x.distance, y.distance);
                off_by_one += d;
            }
        }
    }
    // Rounding ties only.
    assert!(off_by_one < 50, "{off_by_one} distances differ by one unit");
}

#[test]
fn the_window_marks_the_walls_occupied_and_the_space_before_them_free() {
    let f = fixture();
    let config = LidarConfig::default();
    let res = 0.5;
    let mut settings = config.settings(res);
    settings.mount.z_m = f.sensor().z;
    let mut pipeline = LidarPipeline::new(Calibration::vlp32c(), settings);
    // The vehicle clock runs 100 µs behind arrival: stamps + 100.
    let start = f.start_us() as u64;
    assert!(pipeline.on_pose(start - 100_000, f.vehicle()));
    assert!(pipeline.on_pose(start + 300_000, f.vehicle()));
    let mut frames = Vec::new();
    for bytes in &f.packets {
        let stamp = DataPacket::parse(bytes).unwrap().timestamp_us;
        if let Some(frame) = pipeline.on_packet(bytes, u64::from(stamp) + 100).unwrap() {
            frames.push(frame);
        }
    }
    assert_eq!(frames.len(), 1, "one revolution closes at the wrap");
    let w = &frames[0].window;
    let g = w.geometry;
    assert_eq!((g.width, g.height), (20, 20));
    let walls = f.walls();
    let sensor = glide_messages::Point2::new(f.sensor().x, f.sensor().y);
    let (mut occupied, mut free, mut unknown) = (0, 0, 0);
    let mut problems = Vec::new();
    for y in 0..g.height {
        for x in 0..g.width {
            let c = g.center_of(x, y);
            let dw = walls.iter().map(|&(a, b)| segment_distance(c, a, b)).fold(f64::INFINITY, f64::min);
            let hidden = walls.iter().any(|&(a, b)| crosses(sensor, c, a, b));
            let state = w.state(x, y);
            match state {
                CellState::Occupied => occupied += 1,
                CellState::Free => free += 1,
                CellState::Unknown => unknown += 1,
            }
            let near_occupied = (-1i64..=1).any(|dy| {
                (-1i64..=1).any(|dx| {
                    let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                    nx >= 0 && ny >= 0 && nx < 20 && ny < 20 && w.state(nx as u32, ny as u32) == CellState::Occupied
                })
            });
            // Tolerance: one cell at wall edges.
            if state == CellState::Occupied && dw > res * (0.5f64.sqrt() + 1.0) {
                problems.push(format!("({x},{y}) occupied {dw:.2} m from any wall"));
            }
            if dw < res / 2.0 && !near_occupied {
                problems.push(format!("({x},{y}) lies on a wall but nothing near it is occupied"));
            }
            if dw > 1.5 * res && !hidden && state != CellState::Free {
                problems.push(format!("({x},{y}) is in plain view, {dw:.2} m from the walls, but {state:?}"));
            }
            if dw > 1.5 * res && hidden && state != CellState::Unknown {
                problems.push(format!("({x},{y}) is behind a wall but {state:?}"));
            }
        }
    }
    assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
    assert!(occupied >= 20 && free >= 150 && unknown >= 20, "{occupied} occupied, {free} free, {unknown} unknown");
    // Emergency braking gets the wall points themselves, in ENU, within 2 cm of a wall.
    let obs = &frames[0].obstacles;
    assert!(obs.points.len() > 1000, "{}", obs.points.len());
    for p in &obs.points {
        let dw = walls.iter().map(|&(a, b)| segment_distance(*p, a, b)).fold(f64::INFINITY, f64::min);
        assert!(dw < 0.02, "obstacle point {p:?} is {dw} m from the walls");
    }
    assert_eq!(obs.validate(frames[0].end_us as u64 + 1), Ok(()));
}
