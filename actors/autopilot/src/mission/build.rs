//! From a plan file or the geofence to the checked mission PX4 receives.
//!
//! Safety at the actuators: every item that flies somewhere must lie inside the geofence
//! (the vehicle's, and the plan's own when it has one), every altitude it flies at within
//! `min_altitude_m`..`max_altitude_m` above the take-off point, in the one frame where that
//! is checkable (MAV_FRAME_GLOBAL_RELATIVE_ALT). A mission that breaks any of these is
//! refused whole, naming the item.

use std::path::Path;

use glide_messages::area::AreaError;
use glide_messages::{Area, Point2};
use glide_params::Datum;
use mavlink::dialects::common::{MavCmd, MavFrame};

use crate::geodesy::FleetDatum;
use crate::mission::config::MissionConfig;
use crate::mission::geometry::inside;
use crate::mission::item::{self, flies_to, sets_altitude, Mission, MissionItem, MissionSizeError};
use crate::mission::plan::{valid_lat_lon, Plan, PlanError};
use crate::mission::survey::{lawnmower, SurveyError};

/// MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, the older name of the relative-altitude frame.
const FRAME_GLOBAL_RELATIVE_ALT_INT: u8 = 6;

/// Why there is no mission to fly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionError {
    /// The plan file.
    #[error("{}: {error}", path.display())]
    Plan {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong with it.
        error: PlanError,
    },
    /// A command the common dialect does not have.
    #[error("{at}: command {command} is not a MAVLink common command")]
    UnknownCommand {
        /// Which item.
        at: String,
        /// Its number.
        command: u16,
    },
    /// A frame the mission cannot be checked in.
    #[error("{at}: frame {frame}: {why}")]
    Frame {
        /// Which item.
        at: String,
        /// Its number.
        frame: u8,
        /// Why not.
        why: &'static str,
    },
    /// A position that is missing or not on the globe.
    #[error("{at}: latitude and longitude (params 5, 6) missing or out of range")]
    Position {
        /// Which item.
        at: String,
    },
    /// An altitude outside the configured band.
    #[error("{at}: altitude {altitude_m} m is outside {min_m}..{max_m} m above the take-off point")]
    Altitude {
        /// Which item.
        at: String,
        /// What it asks for (NaN when missing).
        altitude_m: f64,
        /// The lowest allowed.
        min_m: f64,
        /// The highest allowed.
        max_m: f64,
    },
    /// A position outside a geofence.
    #[error("{at}: ({east_m:.1} E, {north_m:.1} N) m is outside {fence}")]
    OutsideFence {
        /// Which item.
        at: String,
        /// Fleet ENU east, metres.
        east_m: f64,
        /// Fleet ENU north, metres.
        north_m: f64,
        /// Which fence.
        fence: &'static str,
    },
    /// A plan with no geofence to check it against.
    #[error(
        "no geofence to check the plan against: give autopilot.offboard.geofence_enu_m, the fleet's area, or a plan with a geoFence polygon"
    )]
    NoFence,
    /// The plan's geofence is not a simple polygon.
    #[error("the plan's geofence: {0}")]
    PlanFence(AreaError),
    /// No plan, and nothing to survey.
    #[error(
        "no plan and no geofence: the generated survey needs an area (autopilot.offboard.geofence_enu_m, or the fleet's area)"
    )]
    NoArea,
    /// The camera's field of view cannot give a footprint.
    #[error("horizontal field of view {0} rad: expected between 0 and π")]
    FieldOfView(f64),
    /// The generated survey.
    #[error("survey: {0}")]
    Survey(#[from] SurveyError),
    /// The item count.
    #[error("{0}")]
    Size(#[from] MissionSizeError),
}

/// The mission `cfg` asks for: its plan file, else a survey generated over `fence` with the
/// camera's horizontal field of view `hfov_rad`. `fence` is the vehicle's geofence (its
/// own or the fleet's area); positions are converted about the fleet `datum`.
pub fn load(cfg: &MissionConfig, fence: Option<&Area>, hfov_rad: f64, datum: &Datum) -> Result<Mission, MissionError> {
    let datum = FleetDatum::new(datum);
    match &cfg.plan {
        Some(path) => {
            let plan = Plan::load(path).map_err(|error| plan_error(path, error))?;
            from_plan(&plan, cfg, fence, &datum)
        }
        None => survey(fence.ok_or(MissionError::NoArea)?, cfg, hfov_rad, &datum),
    }
}

fn plan_error(path: &Path, error: PlanError) -> MissionError {
    MissionError::Plan { path: path.to_path_buf(), error }
}

/// The across-track width a nadir camera with horizontal field of view `hfov_rad` sees from
/// `altitude_m`, metres.
pub fn footprint_m(altitude_m: f64, hfov_rad: f64) -> f64 {
    2.0 * altitude_m * (0.5 * hfov_rad).tan()
}

/// The lawn-mower over `area` at `cfg.altitude_m`: a take-off there, then the survey's
/// waypoints (acceptance radius `cfg.acceptance_radius_m`).
pub fn survey(area: &Area, cfg: &MissionConfig, hfov_rad: f64, datum: &FleetDatum) -> Result<Mission, MissionError> {
    if !(hfov_rad > 0.0 && hfov_rad < std::f64::consts::PI) {
        return Err(MissionError::FieldOfView(hfov_rad));
    }
    let alt = cfg.altitude_m;
    let spacing = footprint_m(alt, hfov_rad) * (1.0 - cfg.side_overlap);
    let s = lawnmower(area, spacing, cfg.fence_margin_m)?;
    let mut items = Vec::with_capacity(s.path.len() + 1);
    let takeoff = [0.0, 0.0, 0.0, f32::NAN];
    let waypoint = [0.0, cfg.acceptance_radius_m as f32, 0.0, f32::NAN];
    let first = s.path.first().copied().ok_or(SurveyError::NoTransect)?;
    for (k, (command, params, at)) in std::iter::once((MavCmd::MAV_CMD_NAV_TAKEOFF, takeoff, first))
        .chain(s.path.iter().map(|&p| (MavCmd::MAV_CMD_NAV_WAYPOINT, waypoint, p)))
        .enumerate()
    {
        let name = || format!("generated item {k}");
        check_altitude(alt, cfg, &name)?;
        if !inside(area, at) {
            return Err(MissionError::OutsideFence { at: name(), east_m: at.x, north_m: at.y, fence: "the geofence" });
        }
        let (lat, lon, _) = datum.to_geodetic(nalgebra::Vector3::new(at.x, at.y, 0.0));
        items.push(MissionItem {
            command,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params,
            x: e7(lat),
            y: e7(lon),
            z: alt as f32,
            autocontinue: true,
        });
    }
    Ok(Mission::new(items)?)
}

fn e7(deg: f64) -> i32 {
    (deg * 1e7).round() as i32
}

fn check_altitude(alt: f64, cfg: &MissionConfig, at: &dyn Fn() -> String) -> Result<(), MissionError> {
    if alt >= cfg.min_altitude_m && alt <= cfg.max_altitude_m {
        Ok(())
    } else {
        Err(MissionError::Altitude { at: at(), altitude_m: alt, min_m: cfg.min_altitude_m, max_m: cfg.max_altitude_m })
    }
}

/// The plan's items as a mission, checked against `fence` and the plan's own geofence.
pub fn from_plan(
    plan: &Plan,
    cfg: &MissionConfig,
    fence: Option<&Area>,
    datum: &FleetDatum,
) -> Result<Mission, MissionError> {
    let enu = |lat: f64, lon: f64| {
        let p = datum.to_enu(lat, lon, 0.0);
        Point2::new(p.x, p.y)
    };
    let plan_fence = match &plan.fence {
        Some(ring) => Some(Area::new(ring.iter().map(|v| enu(v[0], v[1])).collect()).map_err(MissionError::PlanFence)?),
        None => None,
    };
    if fence.is_none() && plan_fence.is_none() {
        return Err(MissionError::NoFence);
    }
    let mut items = Vec::with_capacity(plan.items.len());
    for (seq, it) in plan.items.iter().enumerate() {
        let name = || format!("item {seq} ({})", it.at);
        let command = item::command(it.command)
            .ok_or_else(|| MissionError::UnknownCommand { at: name(), command: it.command })?;
        let p = it.params;
        let param = |i: usize| p[i].map_or(f32::NAN, |v| v as f32);
        let positioned = flies_to(command) || sets_altitude(command);
        let frame = if positioned {
            if it.frame != MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT as u8 && it.frame != FRAME_GLOBAL_RELATIVE_ALT_INT {
                return Err(MissionError::Frame {
                    at: name(),
                    frame: it.frame,
                    why:
                        "a position is flown only relative to the take-off altitude (MAV_FRAME_GLOBAL_RELATIVE_ALT, 3)",
                });
            }
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
        } else {
            item::frame(it.frame).ok_or(MissionError::Frame { at: name(), frame: it.frame, why: "not a MAV_FRAME" })?
        };
        let alt = p[6].unwrap_or(f64::NAN);
        if sets_altitude(command) {
            check_altitude(alt, cfg, &name)?;
        } else if flies_to(command) && !(alt.is_finite() && alt <= cfg.max_altitude_m) {
            return Err(MissionError::Altitude {
                at: name(),
                altitude_m: alt,
                min_m: f64::NEG_INFINITY,
                max_m: cfg.max_altitude_m,
            });
        }
        let (x, y) = if flies_to(command) {
            let (Some(lat), Some(lon)) = (p[4], p[5]) else { return Err(MissionError::Position { at: name() }) };
            if !valid_lat_lon([lat, lon]) {
                return Err(MissionError::Position { at: name() });
            }
            let at = enu(lat, lon);
            for (f, which) in [(fence, "the geofence"), (plan_fence.as_ref(), "the plan's geofence")] {
                if f.is_some_and(|f| !inside(f, at)) {
                    return Err(MissionError::OutsideFence { at: name(), east_m: at.x, north_m: at.y, fence: which });
                }
            }
            (e7(lat), e7(lon))
        } else {
            let int =
                |v: Option<f64>| v.map_or(0, |v| v.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32);
            (int(p[4]), int(p[5]))
        };
        items.push(MissionItem {
            command,
            frame,
            params: [param(0), param(1), param(2), param(3)],
            x,
            y,
            z: if alt.is_finite() { alt as f32 } else { 0.0 },
            autocontinue: it.autocontinue,
        });
    }
    Ok(Mission::new(items)?)
}
