//! LiDAR packet → window latency at the VLP-32C's 10 Hz, and CPU per second of LiDAR.
//!
//! Two seconds of packets (strongest return, 1507 packets/s, 10 Hz) from the encoder over a
//! yard of walls and boxes, the cart driving through it at 5 m/s, are fed to the pipeline
//! as the UDP shell feeds it, ten times over. Latency: the time of the `on_packet` call that
//! closes a revolution (the deskew, ground removal and rasterisation of the whole turn
//! happen there; decoding is spread over the turn's packets). CPU per second of LiDAR: all
//! `on_packet` time over the seconds of data. Baseline, same run: decoding alone (parse and
//! points of every packet). Prints one JSON line and writes `bench/results/lidar.json`.

use std::time::{Duration, Instant};

use glide_lidar::encode::{BoxObstacle, Encoder, Scene, SensorPose, Wall};
use glide_lidar::packet::DataPacket;
use glide_lidar::points::packet_points;
use glide_lidar::timing::{packet_period_us, packets_per_second};
use glide_lidar::{Calibration, LidarConfig, LidarPipeline, ReturnMode};
use glide_messages::{Point2, Pose2};

const SECONDS: usize = 2;
const ROUNDS: usize = 10;
const SPEED_MPS: f64 = 5.0;

fn quantile_us(v: &[Duration], q: f64) -> f64 {
    let mut v: Vec<u128> = v.iter().map(Duration::as_nanos).collect();
    v.sort_unstable();
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    (v[rank - 1] as f64 / 1000.0 * 1000.0).round() / 1000.0
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn scene() -> Scene {
    let wall = |ax, ay, bx, by| Wall { a: Point2::new(ax, ay), b: Point2::new(bx, by), height_m: 2.0 };
    let boxed =
        |x: f64, y: f64| BoxObstacle { min: Point2::new(x, y), max: Point2::new(x + 1.0, y + 0.8), height_m: 1.2 };
    Scene {
        walls: vec![wall(-5.0, 4.0, 30.0, 4.0), wall(-5.0, -4.0, 30.0, -4.0), wall(30.0, -4.0, 30.0, 4.0)],
        boxes: vec![boxed(6.0, 1.5), boxed(9.0, -2.5), boxed(14.0, 0.5)],
        ground: true,
    }
}

fn main() {
    let enc = Encoder::vlp32c();
    let n = (packets_per_second(ReturnMode::Strongest) * SECONDS as f64).ceil() as usize + 1;
    let start_us = 5_000_000.0;
    let at = |t: f64| SensorPose { x: SPEED_MPS * t / 1e6, y: 0.0, z: 1.8, yaw_rad: 0.0 };
    let packets = enc.encode(&scene(), at, start_us, 0.0, n);
    let period = packet_period_us(ReturnMode::Strongest);
    let arrival = |i: usize| (start_us + i as f64 * period) as u64 + 200;
    let cal = Calibration::vlp32c();
    let settings = LidarConfig::default().settings(0.5);

    let (mut latency, mut other, mut decode_only) = (Vec::new(), Vec::new(), Vec::new());
    let (mut cpu_full, mut cpu_decode) = (Duration::ZERO, Duration::ZERO);
    let mut points = Vec::with_capacity(80_000);
    for _ in 0..ROUNDS {
        let mut pipeline = LidarPipeline::new(cal.clone(), settings);
        let mut next_pose = 0usize;
        for (i, p) in packets.iter().enumerate() {
            // Poses at 50 Hz, delivered as they become due.
            while (next_pose as f64) * 20_000.0 <= i as f64 * period + 20_000.0 {
                let t = start_us + next_pose as f64 * 20_000.0;
                pipeline.on_pose(t as u64, Pose2::new(SPEED_MPS * (t - start_us) / 1e6, 0.0, 0.0));
                next_pose += 1;
            }
            let t0 = Instant::now();
            let frame = pipeline.on_packet(p, arrival(i)).expect("valid packet");
            let dt = t0.elapsed();
            cpu_full += dt;
            match frame {
                Some(f) => {
                    std::hint::black_box(&f);
                    if f.complete {
                        latency.push(dt);
                    }
                }
                None => other.push(dt),
            }
        }
        for p in &packets {
            let t0 = Instant::now();
            let parsed = DataPacket::parse(p).expect("valid packet");
            points.clear();
            packet_points(&parsed, &cal, 0.0, &mut points);
            std::hint::black_box(&points);
            let dt = t0.elapsed();
            cpu_decode += dt;
            decode_only.push(dt);
        }
    }
    let lidar_s = (ROUNDS * SECONDS) as f64;
    let cpu_full_ms = cpu_full.as_secs_f64() * 1e3 / lidar_s;
    let cpu_decode_ms = cpu_decode.as_secs_f64() * 1e3 / lidar_s;
    let summary = serde_json::json!({
        "bench": "lidar",
        "packets_per_s": round3(packets_per_second(ReturnMode::Strongest)),
        "rotation_hz": enc.rotation_hz,
        "window": "10 m at 0.5 m",
        "speed_mps": SPEED_MPS,
        "revolutions": latency.len(),
        "packet_to_window_latency": {
            "p50_us": quantile_us(&latency, 0.5),
            "p99_us": quantile_us(&latency, 0.99),
            "max_us": quantile_us(&latency, 1.0),
        },
        "other_packets": { "p50_us": quantile_us(&other, 0.5), "p99_us": quantile_us(&other, 0.99) },
        "baseline_decode_only_per_packet": {
            "p50_us": quantile_us(&decode_only, 0.5),
            "p99_us": quantile_us(&decode_only, 0.99),
        },
        "cpu_ms_per_lidar_s": round3(cpu_full_ms),
        "baseline_decode_only_cpu_ms_per_lidar_s": round3(cpu_decode_ms),
        "cpu_fraction_of_one_core": round3(cpu_full_ms / 1e3),
        "full_over_decode_only_cpu": round3(cpu_full_ms / cpu_decode_ms),
    });
    println!("{summary}");
    write_result(summary);
}

/// `bench/results/lidar.json`, with the machine, the UTC date and the commit, in the
/// workspace's benchmark record format.
fn write_result(summary: serde_json::Value) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .map_or("unknown", str::trim);
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(&root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"]).map(|h| {
        let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
        if dirty {
            format!("{h}+dirty")
        } else {
            h
        }
    });
    let date = std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%dT%H:%M:%SZ"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let record = serde_json::json!({
        "bench": "lidar",
        "machine": {
            "cpu": cpu,
            "cores": std::thread::available_parallelism().map_or(0, |n| n.get()),
            "os": std::env::consts::OS,
            "arch": std::env::consts::ARCH,
        },
        "date_utc": date,
        "commit": commit,
        "summary": summary,
    });
    let path = root.join("bench/results/lidar.json");
    let text = serde_json::to_string_pretty(&record).unwrap_or_default() + "\n";
    if let Err(e) = std::fs::write(&path, text) {
        eprintln!("warning: {} not written: {e}", path.display());
    }
}
