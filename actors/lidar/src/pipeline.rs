//! The sans-IO driver: packets and poses in, one window and one obstacle cloud out per
//! revolution.
//!
//! `on_packet` parses a packet, puts its time on the vehicle clock ([`SensorClock`]),
//! gathers its points into the revolution under way and, when the azimuth wraps, places
//! the finished revolution in ENU with the pose at each firing ([`crate::deskew`]), removes
//! the ground and rasterises it ([`crate::raster`]). The UDP shell and the simulator both
//! drive it; it keeps no clock of its own.

use glide_emergency_brake::ObstaclePoints;
use glide_mapping::LidarWindow;
use glide_messages::{Point2, Pose2};

use crate::calibration::Calibration;
use crate::clock::SensorClock;
use crate::deskew::{deskew_into, EnuPoint};
use crate::packet::{DataPacket, PacketError, PacketErrorKind};
use crate::pose::{Mount, PoseHistory};
use crate::raster::{GroundFilter, Rasteriser, WindowSpec};
use crate::revolution::RevolutionAssembler;

/// What the pipeline needs besides the calibration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineSettings {
    /// Where the sensor sits on the vehicle.
    pub mount: Mount,
    /// Which points are obstacles.
    pub filter: GroundFilter,
    /// The window.
    pub window: WindowSpec,
    /// How far around each obstacle point an obstacle may reach (range accuracy and
    /// compensation error), metres.
    pub point_extent_m: f64,
}

/// One revolution, processed.
#[derive(Debug, Clone, PartialEq)]
pub struct LidarFrame {
    /// The window around the vehicle at `end_us`.
    pub window: LidarWindow,
    /// The obstacle points in range, captured at `end_us`.
    pub obstacles: ObstaclePoints,
    /// Every return of the revolution in ENU (ground and overhangs included), for other
    /// consumers of the cloud.
    pub points: Vec<EnuPoint>,
    /// The first firing, vehicle clock, microseconds.
    pub start_us: f64,
    /// The last firing, vehicle clock, microseconds.
    pub end_us: f64,
    /// Whether the revolution began at the azimuth wrap (not the partial first one).
    pub complete: bool,
}

/// What the pipeline has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PipelineCounters {
    /// Packets given to it.
    pub packets: u64,
    /// Packets refused, by [`PacketErrorKind::index`].
    pub bad_packets: [u64; PacketErrorKind::ALL.len()],
    /// Revolutions turned into frames.
    pub revolutions: u64,
    /// Revolutions dropped for want of a pose at their firing times.
    pub revolutions_without_pose: u64,
}

impl PipelineCounters {
    /// Packets refused for `kind`.
    pub fn bad(&self, kind: PacketErrorKind) -> u64 {
        self.bad_packets[kind.index()]
    }

    /// Packets refused, all reasons.
    pub fn bad_total(&self) -> u64 {
        self.bad_packets.iter().sum()
    }
}

/// The LiDAR's sans-IO driver.
#[derive(Debug, Clone)]
pub struct LidarPipeline {
    calibration: Calibration,
    settings: PipelineSettings,
    clock: SensorClock,
    assembler: RevolutionAssembler,
    poses: PoseHistory,
    rasteriser: Rasteriser,
    counters: PipelineCounters,
}

impl LidarPipeline {
    /// A pipeline with no packet or pose yet.
    pub fn new(calibration: Calibration, settings: PipelineSettings) -> Self {
        Self {
            calibration,
            settings,
            clock: SensorClock::new(),
            assembler: RevolutionAssembler::new(),
            poses: PoseHistory::default(),
            rasteriser: Rasteriser::new(),
            counters: PipelineCounters::default(),
        }
    }

    /// The vehicle's pose at `t_us` (vehicle clock); `false` when refused (not newer than
    /// the last, or not finite).
    pub fn on_pose(&mut self, t_us: u64, pose: Pose2) -> bool {
        self.poses.push(t_us, pose)
    }

    /// One UDP payload that arrived at `arrival_us` (vehicle clock); the frame of the
    /// revolution it closes, if any.
    pub fn on_packet(&mut self, bytes: &[u8], arrival_us: u64) -> Result<Option<LidarFrame>, PacketError> {
        self.counters.packets += 1;
        let packet = match DataPacket::parse(bytes) {
            Ok(p) => p,
            Err(e) => {
                self.counters.bad_packets[e.kind().index()] += 1;
                return Err(e);
            }
        };
        let packet_time = self.clock.observe(packet.timestamp_us, arrival_us);
        Ok(self.on_parsed(&packet, packet_time))
    }

    /// A parsed packet whose first firing was at `packet_time_us` (vehicle clock), for a
    /// caller that keeps the time itself (the simulator).
    pub fn on_parsed(&mut self, packet: &DataPacket, packet_time_us: f64) -> Option<LidarFrame> {
        let revolution = self.assembler.push(packet, &self.calibration, packet_time_us)?;
        let mut points = Vec::with_capacity(revolution.points.len());
        if deskew_into(&revolution.points, &self.poses, &self.settings.mount, &mut points).is_err() {
            self.counters.revolutions_without_pose += 1;
            return None;
        }
        let Some(vehicle) = self.poses.at(revolution.end_us) else {
            self.counters.revolutions_without_pose += 1;
            return None;
        };
        let s = &self.settings;
        let captured_us = revolution.end_us.max(0.0).round() as u64;
        let (window, obstacles) = self.rasteriser.rasterise(
            &points,
            &s.filter,
            &s.window,
            Point2::new(vehicle.x, vehicle.y),
            captured_us,
            s.point_extent_m,
        );
        self.counters.revolutions += 1;
        Some(LidarFrame {
            window,
            obstacles,
            points,
            start_us: revolution.start_us,
            end_us: revolution.end_us,
            complete: revolution.complete,
        })
    }

    /// What it has seen so far.
    pub fn counters(&self) -> PipelineCounters {
        self.counters
    }

    /// The sensor-to-vehicle clock offset, once a packet was seen, microseconds.
    pub fn clock_offset_us(&self) -> Option<f64> {
        self.clock.offset_us()
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// The settings in use.
    pub fn settings(&self) -> &PipelineSettings {
        &self.settings
    }
}
