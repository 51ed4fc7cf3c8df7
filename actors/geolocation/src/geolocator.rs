//! The geolocation core: one frame's pixel boxes, the pose at its capture time and the GNSS
//! fix in; victims (after consensus), obstacle footprints and the frame's observed ground
//! out. A step function: no clock, no I/O.

use glide_messages::geometry::Point2;
use glide_messages::wire::ObstacleClass;
use serde::{Deserialize, Serialize};

use crate::config::{GeolocationConfig, GnssFix};
use crate::consensus::{Consensus, Hit};
use crate::projection::{roll_pitch_deg, CameraPose, Projector};
use crate::record::GeoState;

/// What a box is, to geolocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BoxKind {
    /// A person to rescue: its centre's ground point goes through consensus.
    Victim,
    /// Something not traversable, of this class: its footprint is reported.
    Obstacle(ObstacleClass),
}

/// One detection in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PixelBox {
    /// What it is.
    pub kind: BoxKind,
    /// Detector score, 0..1.
    pub score: f32,
    /// (x1, y1, x2, y2), frame pixels in the detector's convention: pixel edges at whole
    /// numbers, the frame spanning 0..width (the camera model puts the top-left pixel's
    /// centre at 0, 0: half a pixel apart, converted here).
    pub bbox: [f32; 4],
}

/// A detector's edge coordinate as the camera model's (pixel centres at whole numbers).
fn to_centre_convention(edge: f64) -> f64 {
    edge - 0.5
}

/// One frame for geolocation.
#[derive(Debug, Clone, Copy)]
pub struct GeoFrame<'a> {
    /// Capture time, microseconds of the vehicle's clock.
    pub capture_us: u64,
    /// Where the camera was at capture.
    pub pose: CameraPose,
    /// Whether the height came from the downward range sensor (else relative altitude).
    pub height_from_range: bool,
    /// The GNSS fix at capture.
    pub fix: GnssFix,
    /// The frame's detections.
    pub boxes: &'a [PixelBox],
}

/// What geolocation reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum GeoReport {
    /// A victim confirmed by consensus.
    Victim {
        /// ENU position, metres.
        position: Point2,
        /// Uncertainty radius (about 2σ), metres.
        uncertainty_m: f64,
        /// Best detector score behind it.
        confidence: f32,
        /// Detections behind it.
        hits: u16,
        /// Capture time of the confirming frame.
        capture_us: u64,
    },
    /// An obstacle's ground footprint (the box's corners projected), counter-clockwise.
    Obstacle {
        /// ENU polygon.
        footprint: Vec<Point2>,
        /// What it is.
        class: ObstacleClass,
        /// Detector score.
        confidence: f32,
        /// Capture time.
        capture_us: u64,
    },
    /// The ground an admitted frame saw (its central region), counter-clockwise.
    Observed {
        /// ENU polygon.
        footprint: Vec<Point2>,
        /// Capture time.
        capture_us: u64,
    },
}

/// Why a frame was not used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dropped {
    /// Rolled or pitched past the gate (degrees).
    Tilt(f64, f64),
    /// The GNSS fix is worse than the configured minimum.
    Fix(GnssFix),
    /// The height above ground is not usable.
    Height,
}

/// Counters of what the gates did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GeoCounters {
    /// Frames admitted.
    pub frames: u64,
    /// Frames dropped by the tilt gate.
    pub tilted: u64,
    /// Frames dropped by the fix gate.
    pub bad_fix: u64,
    /// Boxes outside the centre region.
    pub off_centre: u64,
    /// Boxes whose ground point could not be found or was too far.
    pub unprojected: u64,
}

/// The geolocation core of one UAV.
#[derive(Debug, Clone)]
pub struct Geolocator {
    config: GeolocationConfig,
    projector: Projector,
    consensus: Consensus,
    counters: GeoCounters,
}

impl Geolocator {
    /// A geolocator for `projector` (the camera and its mount) under `config`.
    pub fn new(config: GeolocationConfig, projector: Projector) -> Self {
        let consensus = Consensus::new(config.association_radius_m, config.hits, config.candidate_expire_s);
        Self { config, projector, consensus, counters: GeoCounters::default() }
    }

    /// What the gates have done so far.
    pub fn counters(&self) -> GeoCounters {
        self.counters
    }

    /// The consensus candidates.
    pub fn consensus(&self) -> &Consensus {
        &self.consensus
    }

    /// What the core has learnt so far (its settings come from its setup).
    pub fn snapshot(&self) -> GeoState {
        GeoState { candidates: self.consensus.candidates().to_vec(), counters: self.counters }
    }

    /// Take up `state` in place of what the core holds; the settings stay.
    pub fn restore(&mut self, state: GeoState) {
        self.consensus.restore(state.candidates);
        self.counters = state.counters;
    }

    /// The gates and consensus settings.
    pub fn config(&self) -> &GeolocationConfig {
        &self.config
    }

    /// The camera and its mount.
    pub fn projector(&self) -> &Projector {
        &self.projector
    }

    /// Whether `frame` passes the frame gates.
    pub fn admit(&self, frame: &GeoFrame<'_>) -> Result<(), Dropped> {
        let (roll, pitch) = roll_pitch_deg(&frame.pose.attitude);
        if roll.abs() > self.config.max_tilt_deg || pitch.abs() > self.config.max_tilt_deg {
            return Err(Dropped::Tilt(roll, pitch));
        }
        if frame.fix < self.config.min_fix {
            return Err(Dropped::Fix(frame.fix));
        }
        let h = frame.pose.height_above_ground_m;
        if !(h.is_finite() && h > 0.0) {
            return Err(Dropped::Height);
        }
        Ok(())
    }

    /// The uncertainty radius (2σ) of a ground point seen `off_nadir` radians from the
    /// vertical in `frame`: attitude error scaled by the slant geometry, GNSS error, and the
    /// height error's lean along the ray.
    pub fn uncertainty_m(&self, frame: &GeoFrame<'_>, off_nadir: f64) -> f64 {
        let h = frame.pose.height_above_ground_m;
        let cos = off_nadir.cos().max(0.05);
        let attitude = h * self.config.attitude_sigma_deg.to_radians() / (cos * cos);
        let sigma_h = if frame.height_from_range {
            self.config.range_height_sigma_m
        } else {
            self.config.altitude_height_sigma_m
        };
        let height = sigma_h * off_nadir.tan();
        let gnss = frame.fix.sigma_m();
        2.0 * (attitude * attitude + height * height + gnss * gnss).sqrt()
    }

    /// Whether (u, v) (centre convention) lies in the central region of the image.
    fn inside_centre(&self, u: f64, v: f64) -> bool {
        let i = &self.projector.camera().intrinsics;
        let (w, h) = (f64::from(i.width), f64::from(i.height));
        let f = self.config.centre_fraction;
        let (mu, mv) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);
        (u - mu).abs() <= f * w / 2.0 && (v - mv).abs() <= f * h / 2.0
    }

    fn ground(&self, frame: &GeoFrame<'_>, u: f64, v: f64) -> Option<(Point2, f64)> {
        let (p, off) = self.projector.ground(u, v, &frame.pose)?;
        let nadir = frame.pose.position_enu_m;
        let range = ((p.x - nadir.x).powi(2) + (p.y - nadir.y).powi(2)).sqrt();
        (range <= self.config.max_ground_range_m).then_some((Point2::new(p.x, p.y), off))
    }

    /// One frame: the reports it leads to, appended to `out`. A dropped frame adds nothing
    /// and says why.
    pub fn on_frame(&mut self, frame: &GeoFrame<'_>, out: &mut Vec<GeoReport>) -> Result<(), Dropped> {
        if let Err(why) = self.admit(frame) {
            match why {
                Dropped::Tilt(..) => self.counters.tilted += 1,
                Dropped::Fix(_) => self.counters.bad_fix += 1,
                Dropped::Height => {}
            }
            return Err(why);
        }
        self.counters.frames += 1;
        for b in frame.boxes {
            let [x1, y1, x2, y2] = b.bbox.map(|v| to_centre_convention(f64::from(v)));
            let (cu, cv) = ((x1 + x2) / 2.0, (y1 + y2) / 2.0);
            if !self.inside_centre(cu, cv) {
                self.counters.off_centre += 1;
                continue;
            }
            match b.kind {
                BoxKind::Victim => {
                    // The bottom centre would be the feet of a standing person; from above a
                    // victim lies on the ground, so the box centre is the point.
                    let Some((point, off)) = self.ground(frame, cu, cv) else {
                        self.counters.unprojected += 1;
                        continue;
                    };
                    let u = self.uncertainty_m(frame, off);
                    if let Hit::Confirmed(c) = self.consensus.add(point, b.score, u, frame.capture_us) {
                        out.push(GeoReport::Victim {
                            position: c.position,
                            uncertainty_m: c.uncertainty_m / f64::from(c.hits).sqrt(),
                            confidence: c.confidence,
                            hits: c.hits,
                            capture_us: frame.capture_us,
                        });
                    }
                }
                BoxKind::Obstacle(class) => {
                    // Image corners in the order that is counter-clockwise on the ground for
                    // a camera looking down (the image's y axis points the other way).
                    let corners = [(x1, y2), (x2, y2), (x2, y1), (x1, y1)];
                    match self.polygon(frame, &corners) {
                        Some(footprint) => out.push(GeoReport::Obstacle {
                            footprint,
                            class,
                            confidence: b.score,
                            capture_us: frame.capture_us,
                        }),
                        None => self.counters.unprojected += 1,
                    }
                }
            }
        }
        let i = &self.projector.camera().intrinsics;
        let (w, h) = (f64::from(i.width), f64::from(i.height));
        let f = self.config.centre_fraction;
        // The central region's corners: pixel edges, in the centre convention.
        let (mx, my) = (w * (1.0 - f) / 2.0 - 0.5, h * (1.0 - f) / 2.0 - 0.5);
        let (ex, ey) = (w - 1.0 - mx, h - 1.0 - my);
        let view = [(mx, ey), (ex, ey), (ex, my), (mx, my)];
        if let Some(footprint) = self.polygon(frame, &view) {
            out.push(GeoReport::Observed { footprint, capture_us: frame.capture_us });
        }
        Ok(())
    }

    /// Pixel corners → a counter-clockwise ENU polygon; `None` when a corner misses the ground.
    fn polygon(&self, frame: &GeoFrame<'_>, corners: &[(f64, f64)]) -> Option<Vec<Point2>> {
        let mut poly: Vec<Point2> =
            corners.iter().map(|&(u, v)| self.ground(frame, u, v).map(|g| g.0)).collect::<Option<_>>()?;
        if signed_area(&poly) < 0.0 {
            poly.reverse();
        }
        Some(poly)
    }
}

/// Twice the signed area (positive: counter-clockwise).
fn signed_area(p: &[Point2]) -> f64 {
    (0..p.len())
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}
