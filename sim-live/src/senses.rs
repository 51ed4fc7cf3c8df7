//! `[live] senses = "packets"`: the simulated cart's GNSS receiver and VLP-32C, in their own
//! formats over UDP, so that the vehicle's real `pose` and `lidar` adapters run.
//!
//! A thread of its own (off the world's 50 Hz tick): every [`BATCH`] it encodes the VLP-32C
//! data packets due since the last batch (1507 a second at 10 Hz, strongest return) from
//! the cart's true pose — extrapolated at its speed to each firing's time — over the world's
//! obstacles as walls of `obstacle_height_m` (and the pop-up box once it is out), and sends
//! them to the `lidar` child's bound address; every `1 / nmea_rate_hz` it sends one datagram
//! of GGA, RMC and HDT from `glide_pose::emit::NmeaEmitter` to the `pose` child's. The
//! packets carry the vehicle's monotonic clock (modulo the hour) as the sensor's time.
//! Where each goes is known only once the child has bound its socket ([`SenseTargets`]):
//! until then nothing is sent.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use glide_lidar::encode::{Encoder, Scene, SensorPose, Wall};
use glide_lidar::pose::Mount;
use glide_lidar::timing;
use glide_messages::{Point2, Pose2};
use glide_params::Datum;
use glide_pose::config::AntennaOffset;
use glide_pose::emit::{EmitInput, NmeaEmitter};
use glide_pose::FixQuality;
use glide_runtime::clock::monotonic_us;

/// How often the thread wakes to encode and send what is due.
pub const BATCH: Duration = Duration::from_millis(10);
/// Obstacles farther than this from the sensor are left out of the scene, metres (the
/// LiDAR adapter keeps returns to `[lidar] max_range_m`, 30 m by default).
const SCENE_RANGE_M: f64 = 60.0;

/// Where the vehicle's adapters listen, set by each once it has bound its socket.
#[derive(Debug, Clone, Default)]
pub struct SenseTargets {
    /// The `pose` child's NMEA socket.
    pub nmea: Arc<Mutex<Option<SocketAddr>>>,
    /// The `lidar` child's packet socket.
    pub lidar: Arc<Mutex<Option<SocketAddr>>>,
}

impl SenseTargets {
    fn get(slot: &Mutex<Option<SocketAddr>>) -> Option<SocketAddr> {
        let mut a = (*slot.lock().unwrap_or_else(|p| p.into_inner()))?;
        if a.ip().is_unspecified() {
            a.set_ip(if a.is_ipv4() { [127, 0, 0, 1].into() } else { std::net::Ipv6Addr::LOCALHOST.into() });
        }
        Some(a)
    }
}

/// The cart as the world last stepped it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Truth {
    /// When, vehicle clock, µs.
    pub(crate) t_us: u64,
    /// The body centre.
    pub(crate) pose: Pose2,
    /// Speed, m/s.
    pub(crate) speed_mps: f64,
    /// Yaw rate, rad/s.
    pub(crate) yaw_rate: f64,
    /// Distance driven, metres.
    pub(crate) driven_m: f64,
}

impl Truth {
    /// The pose at `t_us`, at constant speed and yaw rate from the last step.
    fn at(&self, t_us: f64) -> Pose2 {
        let dt = (t_us - self.t_us as f64) * 1e-6;
        let h = self.pose.heading_rad + self.yaw_rate * dt / 2.0;
        let d = self.speed_mps * dt;
        Pose2::new(self.pose.x + d * h.cos(), self.pose.y + d * h.sin(), self.pose.heading_rad + self.yaw_rate * dt)
    }
}

/// What the thread is made of.
pub(crate) struct SensesSetup {
    pub(crate) targets: SenseTargets,
    pub(crate) datum: Datum,
    pub(crate) antenna: AntennaOffset,
    pub(crate) mount: Mount,
    pub(crate) nmea_rate_hz: f64,
    pub(crate) quality: FixQuality,
    pub(crate) fix_drop: Option<crate::FixDrop>,
    /// The world's obstacle rings and their height.
    pub(crate) walls: Vec<Wall>,
    /// The pop-up box's ring, once it is out.
    pub(crate) pop_up: Arc<Mutex<Option<Vec<Point2>>>>,
    pub(crate) obstacle_height_m: f64,
    pub(crate) truth: Arc<Mutex<Option<Truth>>>,
    /// CPU time the thread has used, µs (for `glide status`).
    pub(crate) cpu_us: Arc<AtomicU64>,
    /// Packets and NMEA datagrams sent.
    pub(crate) packets: Arc<AtomicU64>,
    pub(crate) sentences: Arc<AtomicU64>,
}

/// The running thread; stopped and joined on drop.
pub(crate) struct SensesThread {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl SensesThread {
    pub(crate) fn spawn(setup: SensesSetup) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        let thread =
            std::thread::Builder::new().name("world-senses".into()).spawn(move || run(setup, socket, &flag))?;
        Ok(Self { stop, thread: Some(thread) })
    }
}

impl Drop for SensesThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The walls of `rings` (each edge a wall of `height_m`).
pub(crate) fn walls_of(rings: &[Vec<Point2>], height_m: f64) -> Vec<Wall> {
    rings.iter().flat_map(|r| (0..r.len()).map(move |i| Wall { a: r[i], b: r[(i + 1) % r.len()], height_m })).collect()
}

fn thread_cpu_us() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (ts.tv_sec.max(0) as u64) * 1_000_000 + (ts.tv_nsec.max(0) as u64) / 1000
}

/// UTC time of day (ms) and date now.
fn utc_now() -> (u32, (i32, u32, u32)) {
    let ms = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_millis() as u64).unwrap_or(0);
    let days = (ms / 86_400_000) as i64;
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = (if mp < 10 { mp + 3 } else { mp - 9 }) as u32;
    let y = (yoe + era * 400 + i64::from(m <= 2)) as i32;
    ((ms % 86_400_000) as u32, (y, m, d))
}

fn run(s: SensesSetup, socket: UdpSocket, stop: &AtomicBool) {
    let encoder = Encoder::vlp32c();
    let emitter = NmeaEmitter::new(&s.datum, s.antenna);
    let period_us = timing::packet_period_us(encoder.return_mode);
    let deg_per_us = 360.0 * encoder.rotation_hz / 1e6;
    let nmea_period_us = 1e6 / s.nmea_rate_hz;
    let start_us = monotonic_us() as f64;
    let mut sent_packets: u64 = 0;
    let mut next_nmea_us = start_us;
    let mut drop_started_us: Option<u64> = None;
    let cpu0 = thread_cpu_us();
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(BATCH);
        let Some(truth) = *s.truth.lock().unwrap_or_else(|p| p.into_inner()) else { continue };
        let now = monotonic_us();
        // NMEA: one datagram per epoch.
        if (now as f64) >= next_nmea_us {
            next_nmea_us = (next_nmea_us + nmea_period_us).max(now as f64);
            let mut quality = s.quality;
            if let Some(d) = &s.fix_drop {
                if truth.driven_m >= d.after_m {
                    let since = *drop_started_us.get_or_insert(now);
                    if (now - since) as f64 * 1e-6 < d.for_s {
                        quality = d.quality;
                    }
                }
            }
            if let Some(to) = SenseTargets::get(&s.targets.nmea) {
                let pose = truth.at(now as f64);
                let (utc_ms, date) = utc_now();
                let input = EmitInput {
                    utc_ms,
                    date,
                    body_enu_m: [pose.x, pose.y, 0.0],
                    yaw_rad: pose.heading_rad,
                    speed_mps: truth.speed_mps.abs(),
                    quality,
                    satellites: 18,
                    hdop: 0.7,
                };
                let text: String = emitter.epoch(&input).iter().map(|l| format!("{l}\r\n")).collect();
                if socket.send_to(text.as_bytes(), to).is_ok() {
                    s.sentences.fetch_add(3, Ordering::Relaxed);
                }
            }
        }
        // LiDAR: every packet due since the last batch.
        let due = ((now as f64 - start_us) / period_us).floor() as u64;
        let n = due.saturating_sub(sent_packets);
        if n == 0 {
            continue;
        }
        let Some(to) = SenseTargets::get(&s.targets.lidar) else {
            sent_packets = due;
            continue;
        };
        // A stalled thread does not send a backlog of old packets: at most 50 ms' worth.
        let n = n.min((50_000.0 / period_us) as u64 + 1);
        let first_us = start_us + (due - n) as f64 * period_us;
        let here = truth.pose;
        let near = |w: &Wall| {
            let d = |p: Point2| (p.x - here.x).hypot(p.y - here.y);
            d(w.a).min(d(w.b)) < SCENE_RANGE_M || segment_distance(here.position(), w.a, w.b) < SCENE_RANGE_M
        };
        let mut walls: Vec<Wall> = s.walls.iter().filter(|w| near(w)).copied().collect();
        if let Some(ring) = &*s.pop_up.lock().unwrap_or_else(|p| p.into_inner()) {
            walls.extend(walls_of(std::slice::from_ref(ring), s.obstacle_height_m));
        }
        let scene = Scene { walls, boxes: Vec::new(), ground: true };
        let mount = s.mount;
        let pose_at = |dt_us: f64| {
            let p = truth.at(first_us + dt_us);
            let (x, y, yaw_rad) = mount.sensor_at(p);
            SensorPose { x, y, z: mount.z_m, yaw_rad }
        };
        let azimuth = (deg_per_us * (first_us - start_us)).rem_euclid(360.0);
        for p in encoder.encode(&scene, pose_at, first_us, azimuth, n as usize) {
            if socket.send_to(&p, to).is_ok() {
                s.packets.fetch_add(1, Ordering::Relaxed);
            }
        }
        sent_packets = due;
        s.cpu_us.store(thread_cpu_us().saturating_sub(cpu0), Ordering::Relaxed);
    }
}

fn segment_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let (ex, ey) = (b.x - a.x, b.y - a.y);
    let len2 = ex * ex + ey * ey;
    let t = if len2 > 0.0 { (((p.x - a.x) * ex + (p.y - a.y) * ey) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a.x + t * ex - p.x).hypot(a.y + t * ey - p.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_date_is_the_civil_one() {
        let (ms, (y, m, d)) = utc_now();
        assert!(ms < 86_400_000);
        assert!(y >= 2024 && (1..=12).contains(&m) && (1..=31).contains(&d));
    }

    #[test]
    fn the_truth_extrapolates_along_the_heading() {
        let t =
            Truth { t_us: 1_000_000, pose: Pose2::new(1.0, 2.0, 0.0), speed_mps: 2.0, yaw_rate: 0.0, driven_m: 0.0 };
        let p = t.at(1_500_000.0);
        assert!((p.x - 2.0).abs() < 1e-9 && (p.y - 2.0).abs() < 1e-9);
    }
}
