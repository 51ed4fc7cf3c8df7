//! The planner in its own process (`[supervisor.children.planner] isolation = "process"`):
//! the wire form of its inputs and plans on the iceoryx2 request/reply channel, and the
//! [`IsolatedActor`] the child process hosts.
//!
//! A request is one postcard [`Request`]: the planning window's cells travel borrowed
//! (written once into the shared-memory loan, read in place by the child); a reply is a
//! postcard `Option<Plan>`.

use std::sync::Arc;

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::GridGeometry;
use glide_messages::local::GridUpdate;
use glide_messages::local::{MapChange, Plan};
use glide_runtime::config::UgvParams;
use glide_runtime::isolation::IsolatedActor;
use serde::{Deserialize, Serialize};

use crate::core::{PlannerCore, PlannerInput};
use crate::PlannerConfig;

/// The name of the planner's child, its services and the hidden subcommand's `--child`.
pub const CHILD_NAME: &str = "planner";

/// Bytes a request or reply may need beyond the window's cells (header, a plan's poses).
pub const MESSAGE_MARGIN_BYTES: usize = 256 * 1024;

/// One input on the wire, with the plan number and stamp the shell assigns.
#[derive(Debug, Serialize, Deserialize)]
pub struct Request<'a> {
    /// The number a plan made now gets.
    pub seq: u64,
    /// Its stamp, microseconds on the shell's clock.
    pub stamp_us: u64,
    /// The input.
    #[serde(borrow)]
    pub input: WireInput<'a>,
}

/// [`PlannerInput`] on the wire.
#[derive(Debug, Serialize, Deserialize)]
pub enum WireInput<'a> {
    /// A planning window.
    Map {
        /// Where it lies.
        geometry: GridGeometry,
        /// Its cell codes (one memcpy on each side, not a byte-by-byte sequence).
        #[serde(serialize_with = "as_bytes")]
        cells: &'a [u8],
        /// What changed.
        change: MapChange,
        /// The window covers the whole operating area.
        encloses_area: bool,
    },
    /// A pose.
    Pose(Pose2),
    /// A target.
    Target(Option<Point2>),
    /// A replan after recovery.
    Replan,
}

fn as_bytes<S: serde::Serializer>(cells: &&[u8], s: S) -> Result<S::Ok, S::Error> {
    s.serialize_bytes(cells)
}

impl<'a> WireInput<'a> {
    /// The wire form of `input` (borrowing the window's cells).
    pub fn of(input: &'a PlannerInput) -> Self {
        match input {
            PlannerInput::Map(g) => WireInput::Map {
                geometry: g.geometry,
                cells: &g.cells,
                change: g.change,
                encloses_area: g.encloses_area,
            },
            PlannerInput::Pose(p) => WireInput::Pose(*p),
            PlannerInput::Target(t) => WireInput::Target(*t),
            PlannerInput::Replan => WireInput::Replan,
        }
    }

    /// Back to an input, checking that the cells fill the geometry.
    pub fn into_input(self) -> Result<PlannerInput, String> {
        Ok(match self {
            WireInput::Map { geometry, cells, change, encloses_area } => {
                let g = geometry;
                let sized = crate::planner::RESOLUTION_RANGE_M.contains(&g.resolution_m);
                if !(sized && g.origin.is_finite()) || g.width == 0 || g.height == 0 {
                    return Err(format!("window geometry {g:?} is not a grid the planner takes"));
                }
                if cells.len() != geometry.len() {
                    return Err(format!(
                        "window of {}x{} cells carries {} bytes",
                        geometry.width,
                        geometry.height,
                        cells.len()
                    ));
                }
                PlannerInput::Map(GridUpdate { geometry, cells: Arc::from(cells), change, encloses_area })
            }
            WireInput::Pose(p) => PlannerInput::Pose(p),
            WireInput::Target(t) => PlannerInput::Target(t),
            WireInput::Replan => PlannerInput::Replan,
        })
    }
}

/// Encode `input` as a request.
pub fn encode_request(input: &PlannerInput, seq: u64, stamp_us: u64) -> Vec<u8> {
    let request = Request { seq, stamp_us, input: WireInput::of(input) };
    postcard::to_stdvec(&request).expect("a request always serialises")
}

/// Decode a reply.
pub fn decode_reply(bytes: &[u8]) -> Result<Option<Plan>, postcard::Error> {
    postcard::from_bytes(bytes)
}

/// The planner core as the child process hosts it.
#[derive(Debug)]
pub struct PlannerHost {
    core: PlannerCore,
}

impl PlannerHost {
    /// A host for the planner of this config and vehicle.
    pub fn new(config: PlannerConfig, ugv: &UgvParams) -> Self {
        Self { core: PlannerCore::new(config, ugv) }
    }
}

impl IsolatedActor for PlannerHost {
    fn handle(&mut self, request: &[u8]) -> Result<Vec<u8>, String> {
        let r: Request<'_> = postcard::from_bytes(request).map_err(|e| format!("malformed request: {e}"))?;
        let plan = self.core.on(r.input.into_input()?, r.seq, r.stamp_us);
        postcard::to_stdvec(&plan).map_err(|e| format!("encoding the plan: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use glide_mapping::{Mapper, MappingConfig};

    use super::*;

    #[test]
    fn the_host_plans_what_the_core_plans() {
        let mut mapper = Mapper::new(MappingConfig::default(), &UgvParams::default());
        let change = mapper.refresh(Point2::default()).unwrap();
        let v = mapper.view();
        let inputs = [
            PlannerInput::Map(GridUpdate {
                geometry: v.geometry,
                cells: Arc::from(v.cells),
                change,
                encloses_area: false,
            }),
            PlannerInput::Pose(Pose2::default()),
            PlannerInput::Target(Some(Point2::new(25.0, 5.0))),
        ];
        let mut host = PlannerHost::new(PlannerConfig::default(), &UgvParams::default());
        let mut core = PlannerCore::new(PlannerConfig::default(), &UgvParams::default());
        for (i, input) in inputs.iter().enumerate() {
            let seq = i as u64 + 1;
            let remote = decode_reply(&host.handle(&encode_request(input, seq, 9)).unwrap()).unwrap();
            assert_eq!(remote, core.on(input.clone(), seq, 9));
        }
        let last = decode_reply(&host.handle(&encode_request(&inputs[2], 4, 9)).unwrap()).unwrap();
        assert_eq!(last, None, "an unchanged target is no reason to replan");
    }

    #[test]
    fn bad_requests_are_refused_not_panicked_on() {
        let mut host = PlannerHost::new(PlannerConfig::default(), &UgvParams::default());
        assert!(host.handle(&[0xff, 0xff, 0xff]).unwrap_err().contains("malformed"));
        let g = GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: 10, height: 10 };
        let change = MapChange { seq: 1, changed: glide_messages::geometry::CellBox::default(), new_obstacles: false };
        let short = Request {
            seq: 1,
            stamp_us: 0,
            input: WireInput::Map { geometry: g, cells: &[0; 3], change, encloses_area: false },
        };
        let err = host.handle(&postcard::to_stdvec(&short).unwrap()).unwrap_err();
        assert!(err.contains("carries 3 bytes"), "{err}");
        let flat = GridGeometry { resolution_m: 0.0, ..g };
        let cells = [0u8; 100];
        let bad = Request {
            seq: 1,
            stamp_us: 0,
            input: WireInput::Map { geometry: flat, cells: &cells, change, encloses_area: false },
        };
        let err = host.handle(&postcard::to_stdvec(&bad).unwrap()).unwrap_err();
        assert!(err.contains("is not a grid the planner takes"), "{err}");
    }
}
