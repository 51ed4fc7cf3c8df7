//! Cutting the stream of packets into revolutions: a revolution ends where the block
//! azimuth wraps past 0° (the sensor's forward axis).

use crate::calibration::Calibration;
use crate::packet::{DataPacket, ReturnMode, BLOCKS};
use crate::points::{block_points, SensorPoint};

/// The most points one revolution may gather before it is cut regardless (a sensor whose
/// azimuth never wraps, stopped or misreporting, must not grow it without end): three
/// revolutions' worth of dual returns at 10 Hz.
pub const MAX_POINTS: usize = 400_000;

/// The points of one turn of the sensor, in firing order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Revolution {
    /// The returns, sensor frame.
    pub points: Vec<SensorPoint>,
    /// The first firing's time, microseconds (the clock the packets' times were given on).
    pub start_us: f64,
    /// The last firing's time, microseconds.
    pub end_us: f64,
    /// Whether it began at an azimuth wrap (the first revolution after a start, or after a
    /// cut at [`MAX_POINTS`], begins wherever the sensor was).
    pub complete: bool,
}

/// Gathers packets into revolutions.
#[derive(Debug, Clone, Default)]
pub struct RevolutionAssembler {
    current: Revolution,
    started: bool,
    last_azimuth: Option<u16>,
}

impl RevolutionAssembler {
    /// An assembler that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// The block at which `packet`'s azimuth wraps, counting from the previous packet's
    /// last block; updates the last azimuth seen.
    fn wrap_in(&mut self, packet: &DataPacket) -> Option<usize> {
        let stride = if packet.return_mode == ReturnMode::Dual { 2 } else { 1 };
        let mut wrap = None;
        for b in (0..BLOCKS).step_by(stride) {
            let az = packet.blocks[b].azimuth;
            // A backward step of more than half a turn is the wrap through 0°; smaller ones
            // are jitter or a reversed spin and do not cut.
            if self.last_azimuth.is_some_and(|last| last > az && last - az > 18_000) && wrap.is_none() {
                wrap = Some(b);
            }
            self.last_azimuth = Some(az);
        }
        wrap
    }

    fn add(
        &mut self,
        packet: &DataPacket,
        calibration: &Calibration,
        packet_time_us: f64,
        blocks: std::ops::Range<usize>,
    ) {
        let before = self.current.points.len();
        block_points(packet, calibration, packet_time_us, blocks, &mut self.current.points);
        if let (Some(first), Some(last)) = (self.current.points.get(before), self.current.points.last()) {
            if before == 0 {
                self.current.start_us = first.time_us;
            }
            self.current.end_us = last.time_us;
        }
    }

    fn take(&mut self, next_complete: bool) -> Revolution {
        let done = std::mem::take(&mut self.current);
        self.current.complete = next_complete;
        done
    }

    /// Add one packet, its first firing at `packet_time_us`; returns the revolution it
    /// closes, if any (empty revolutions are not returned).
    pub fn push(&mut self, packet: &DataPacket, calibration: &Calibration, packet_time_us: f64) -> Option<Revolution> {
        if !self.started {
            self.started = true;
            self.current.complete = false;
        }
        let mut out = None;
        match self.wrap_in(packet) {
            Some(b) => {
                self.add(packet, calibration, packet_time_us, 0..b);
                let done = self.take(true);
                if !done.points.is_empty() {
                    out = Some(done);
                }
                self.add(packet, calibration, packet_time_us, b..BLOCKS);
            }
            None => self.add(packet, calibration, packet_time_us, 0..BLOCKS),
        }
        if out.is_none() && self.current.points.len() >= MAX_POINTS {
            out = Some(self.take(false));
        }
        out
    }

    /// Points gathered towards the revolution under way.
    pub fn pending(&self) -> usize {
        self.current.points.len()
    }
}
