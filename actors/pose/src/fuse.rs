//! The NMEA pose-source core: lines and their receive times in, [`PoseFix`]es out.
//!
//! Sentences are grouped into epochs by the UTC time GGA, RMC and GST carry (HDT and THS
//! carry none and belong to the epoch they arrive in). An epoch is handed out as soon as it
//! is complete — a GGA, plus an RMC, a GST and a heading where the stream has carried them in the
//! last [`STREAM_MEMORY_US`] — or when the next epoch begins, whichever is first; receivers
//! order an epoch's sentences differently, and this works for any order.

use glide_messages::Pose2;
use glide_params::Datum;

use crate::config::{AntennaOffset, HeadingSource, PoseSourceConfig};
use crate::enu::{antenna_to_body, true_heading_to_yaw, FleetEnu};
use crate::fix::{HeadingOrigin, PoseFix};
use crate::gate::us;
use crate::nmea::{parse_line, BadCounts, Gga, Gst, Rmc, Sentence, UtcMillis};

/// A sentence type the stream has carried within this long is waited for in each epoch, µs.
pub const STREAM_MEMORY_US: u64 = 2_000_000;

/// What a source has seen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceCounters {
    /// Lines that were well-formed sentences (of any type).
    pub sentences: u64,
    /// Lines rejected, by reason.
    pub bad: BadCounts,
    /// Fixes handed out.
    pub fixes: u64,
    /// Epochs whose GGA had no position (fix quality 0, or empty fields): no fix handed out.
    pub no_position: u64,
}

#[derive(Debug, Clone, Default)]
struct Epoch {
    utc_ms: Option<UtcMillis>,
    gga: Option<(Gga, u64)>,
    rmc: Option<Rmc>,
    gst: Option<Gst>,
    heading: bool,
}

impl Epoch {
    /// Whether a sentence stamped `utc_ms` belongs to another epoch (`already`: this epoch
    /// holds a sentence of its type).
    fn is_other(&self, utc_ms: Option<UtcMillis>, already: bool) -> bool {
        already || matches!((self.utc_ms, utc_ms), (Some(a), Some(b)) if a != b)
    }
}

#[derive(Debug, Clone, Copy)]
struct Heading {
    yaw_rad: f64,
    time_us: u64,
    origin: HeadingOrigin,
}

/// The pose-source core of one NMEA stream.
#[derive(Debug, Clone)]
pub struct PoseSourceCore {
    enu: FleetEnu,
    heading_source: HeadingSource,
    course_min_speed_mps: f64,
    max_heading_age_us: u64,
    antenna: AntennaOffset,
    epoch: Option<Epoch>,
    /// A heading arrived since the last epoch was handed out, before the next one opened.
    heading_before_epoch: bool,
    true_heading: Option<Heading>,
    last_heading: Option<Heading>,
    last_rmc_us: Option<u64>,
    last_gst_us: Option<u64>,
    last_true_heading_us: Option<u64>,
    counters: SourceCounters,
}

impl PoseSourceCore {
    /// A core for `cfg` about the fleet `datum`.
    pub fn new(cfg: &PoseSourceConfig, datum: &Datum) -> Self {
        Self {
            enu: FleetEnu::new(datum),
            heading_source: cfg.heading,
            course_min_speed_mps: cfg.course_min_speed_mps,
            max_heading_age_us: us(cfg.gate.max_heading_age_s),
            antenna: cfg.antenna,
            epoch: None,
            heading_before_epoch: false,
            true_heading: None,
            last_heading: None,
            last_rmc_us: None,
            last_gst_us: None,
            last_true_heading_us: None,
            counters: SourceCounters::default(),
        }
    }

    /// What the core has seen so far.
    pub fn counters(&self) -> SourceCounters {
        self.counters
    }

    /// One line (without CR/LF) received at `time_us` (µs, monotonic). Returns the fixes
    /// it completes (at most two: the previous epoch and this one).
    pub fn on_line(&mut self, line: &[u8], time_us: u64) -> Vec<PoseFix> {
        match parse_line(line) {
            Ok(s) => {
                self.counters.sentences += 1;
                self.on_sentence(s, time_us)
            }
            Err(why) => {
                self.counters.bad.count(&why);
                Vec::new()
            }
        }
    }

    /// Count a line dropped before parsing (longer than the line limit).
    pub fn count_overlong(&mut self, len: usize) {
        self.counters.bad.count(&crate::nmea::BadSentence::TooLong { len });
    }

    /// One decoded sentence received at `time_us`.
    pub fn on_sentence(&mut self, sentence: Sentence, time_us: u64) -> Vec<PoseFix> {
        let mut out = Vec::new();
        match sentence {
            Sentence::Gga(g) => {
                self.open_for(g.utc_ms, |e| e.gga.is_some(), &mut out);
                self.epoch_mut().gga = Some((g, time_us));
            }
            Sentence::Rmc(r) => {
                self.last_rmc_us = Some(time_us);
                self.open_for(r.utc_ms, |e| e.rmc.is_some(), &mut out);
                self.epoch_mut().rmc = Some(r);
            }
            Sentence::Gst(s) => {
                self.last_gst_us = Some(time_us);
                self.open_for(s.utc_ms, |e| e.gst.is_some(), &mut out);
                self.epoch_mut().gst = Some(s);
            }
            Sentence::Heading(h) => {
                self.last_true_heading_us = Some(time_us);
                self.true_heading = Some(Heading {
                    yaw_rad: true_heading_to_yaw(h.heading_deg),
                    time_us,
                    origin: HeadingOrigin::TrueHeading,
                });
                match self.epoch.as_mut() {
                    Some(e) if !e.heading => e.heading = true,
                    // A second heading in one epoch, or one before the epoch's first
                    // time-stamped sentence: it belongs to the next.
                    _ => self.heading_before_epoch = true,
                }
            }
            Sentence::Other => return out,
        }
        if self.epoch.as_ref().is_some_and(|e| self.is_complete(e, time_us)) {
            if let Some(f) = self.close() {
                out.push(f);
            }
        }
        out
    }

    /// End of the stream (or a long silence): hand out the pending epoch, if it has a fix.
    pub fn flush(&mut self) -> Option<PoseFix> {
        self.close()
    }

    fn epoch_mut(&mut self) -> &mut Epoch {
        self.epoch.get_or_insert_with(Epoch::default)
    }

    /// Make sure the open epoch is the one of a sentence stamped `utc_ms`: close the open one
    /// if the sentence belongs to another (or it already holds one of this type).
    fn open_for(&mut self, utc_ms: Option<UtcMillis>, has: impl Fn(&Epoch) -> bool, out: &mut Vec<PoseFix>) {
        if let Some(e) = &self.epoch {
            if e.is_other(utc_ms, has(e)) {
                if let Some(f) = self.close() {
                    out.push(f);
                }
            }
        }
        if self.epoch.is_none() {
            let heading = std::mem::take(&mut self.heading_before_epoch);
            self.epoch = Some(Epoch { heading, ..Epoch::default() });
        }
        let e = self.epoch_mut();
        if e.utc_ms.is_none() {
            e.utc_ms = utc_ms;
        }
    }

    fn is_complete(&self, e: &Epoch, now_us: u64) -> bool {
        let recent = |t: Option<u64>| t.is_some_and(|t| now_us.saturating_sub(t) <= STREAM_MEMORY_US);
        let wants_heading = self.heading_source != HeadingSource::Course && recent(self.last_true_heading_us);
        e.gga.is_some()
            && (e.rmc.is_some() || !recent(self.last_rmc_us))
            && (e.gst.is_some() || !recent(self.last_gst_us))
            && (e.heading || !wants_heading)
    }

    /// Close the open epoch; its fix if it has a position.
    fn close(&mut self) -> Option<PoseFix> {
        let e = self.epoch.take()?;
        let (gga, time_us) = e.gga?;
        let (Some(lat), Some(lon)) = (gga.latitude_deg, gga.longitude_deg) else {
            self.counters.no_position += 1;
            return None;
        };
        if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
            self.counters.no_position += 1;
            return None;
        }
        let height = gga.ellipsoidal_height_m();
        let mut antenna = self.enu.to_enu(lat, lon, height.unwrap_or(0.0));
        if height.is_none() {
            antenna[2] = 0.0;
        }
        let rmc = e.rmc.filter(|r| r.valid);
        let speed_mps = rmc.and_then(|r| r.speed_mps);
        let heading = self.choose_heading(rmc, time_us);
        let (body, yaw, heading_time_us, heading_origin) = match heading {
            Some(h) => (antenna_to_body(antenna, &self.antenna, h.yaw_rad), h.yaw_rad, Some(h.time_us), h.origin),
            // Without a heading only the antenna's height above the centre can be undone.
            None => ([antenna[0], antenna[1], antenna[2] - self.antenna.up_m], 0.0, None, HeadingOrigin::None),
        };
        self.counters.fixes += 1;
        Some(PoseFix {
            pose: Pose2::new(body[0], body[1], yaw),
            z_m: body[2],
            speed_mps,
            quality: gga.quality,
            position_sigma_m: e.gst.and_then(|g| g.horizontal_sigma_m()),
            time_us,
            heading_time_us,
            heading_origin,
        })
    }

    /// The heading for a fix at `time_us`: the configured source, else the last heading (with
    /// its old time, so that the gate sees its age).
    fn choose_heading(&mut self, rmc: Option<Rmc>, time_us: u64) -> Option<Heading> {
        let fresh_true = self.true_heading.filter(|h| time_us.abs_diff(h.time_us) <= self.max_heading_age_us);
        let course = rmc.and_then(|r| match (r.course_deg, r.speed_mps) {
            (Some(c), Some(v)) if v >= self.course_min_speed_mps => {
                Some(Heading { yaw_rad: true_heading_to_yaw(c), time_us, origin: HeadingOrigin::Course })
            }
            _ => None,
        });
        let chosen = match self.heading_source {
            HeadingSource::TrueHeading => self.true_heading,
            HeadingSource::Course => course,
            HeadingSource::TrueHeadingThenCourse => fresh_true.or(course),
        };
        if let Some(h) = chosen {
            self.last_heading = Some(h);
        }
        chosen.or(self.last_heading)
    }
}
