//! The simulated PX4's mission: the vehicle side of the upload protocol, and the mission
//! it flies in AUTO.MISSION.
//!
//! Download: MISSION_COUNT starts it (more items than `capacity` is refused with
//! MAV_MISSION_NO_SPACE), each item is asked for with MISSION_REQUEST_INT in order, an item
//! other than the one asked for is answered by asking again, a position in a frame other
//! than MAV_FRAME_GLOBAL_RELATIVE_ALT is refused (MAV_MISSION_UNSUPPORTED_FRAME), and the
//! last item is acknowledged with MAV_MISSION_ACCEPTED (again if it comes again).
//!
//! Upload (a ground station or a restarted companion reads the mission back):
//! MISSION_REQUEST_LIST is answered with MISSION_COUNT, each MISSION_REQUEST_INT with that
//! MISSION_ITEM_INT (in the `_INT` frame, as PX4 reports it; one that is not there with
//! MAV_MISSION_INVALID_SEQUENCE), and the reader's MISSION_ACK ends it.
//!
//! Flight: the current item is a target (take-off: straight up from where it began; a
//! waypoint, loiter or landing: its position; return to launch: above the origin); it is
//! reached within the acceptance radius (the waypoint's param 2, else the configured one)
//! and 1 m in height, then reported and the next one becomes current. Items without a
//! position are done at once. After the last one the vehicle holds its target, as PX4
//! does in AUTO.MISSION at the end of a mission.

use mavlink::dialects::common::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MISSION_ACK_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA,
    MISSION_REQUEST_INT_DATA,
};
use nalgebra::Vector3;

use crate::geodesy::FleetDatum;
use crate::mission::item::{flies_to, sets_altitude};

/// Height within which an item's altitude counts as reached, metres.
const ALTITUDE_ACCEPTANCE_M: f64 = 1.0;

/// The simulated vehicle's mission.
#[derive(Debug, Clone)]
pub(crate) struct SimMission {
    capacity: u16,
    acceptance_radius_m: f64,
    datum: FleetDatum,
    origin_enu_m: Vector3<f64>,
    items: Vec<MISSION_ITEM_INT_DATA>,
    download: Option<(u16, Vec<MISSION_ITEM_INT_DATA>)>,
    current: u16,
    finished: bool,
    /// Where the vehicle was when the current item began.
    anchor: Option<Vector3<f64>>,
    reached: Vec<u16>,
    downloads: u32,
    uploads: u32,
}

impl SimMission {
    pub(crate) fn new(capacity: u16, acceptance_radius_m: f64, datum: FleetDatum, origin_enu_m: Vector3<f64>) -> Self {
        Self {
            capacity,
            acceptance_radius_m,
            datum,
            origin_enu_m,
            items: Vec::new(),
            download: None,
            current: 0,
            finished: false,
            anchor: None,
            reached: Vec::new(),
            downloads: 0,
            uploads: 0,
        }
    }

    /// The stored mission.
    pub(crate) fn items(&self) -> &[MISSION_ITEM_INT_DATA] {
        &self.items
    }

    /// Missions accepted so far.
    pub(crate) fn downloads(&self) -> u32 {
        self.downloads
    }

    /// Read-backs of the stored mission completed so far (every item sent).
    pub(crate) fn uploads(&self) -> u32 {
        self.uploads
    }

    /// The item flown now.
    pub(crate) fn current(&self) -> u16 {
        self.current
    }

    /// Items reached since last asked, in order.
    pub(crate) fn take_reached(&mut self) -> Vec<u16> {
        std::mem::take(&mut self.reached)
    }

    /// The answer to a mission message from `peer` (system, component), if any.
    pub(crate) fn receive(&mut self, msg: &MavMessage, peer: (u8, u8)) -> Option<MavMessage> {
        let ack = |mavtype| {
            Some(MavMessage::MISSION_ACK(MISSION_ACK_DATA { target_system: peer.0, target_component: peer.1, mavtype }))
        };
        let request = |seq| {
            Some(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: peer.0,
                target_component: peer.1,
            }))
        };
        match msg {
            MavMessage::MISSION_CLEAR_ALL(_) => {
                self.download = None;
                self.store(Vec::new());
                ack(MavMissionResult::MAV_MISSION_ACCEPTED)
            }
            MavMessage::MISSION_COUNT(c) if c.count > self.capacity => {
                self.download = None;
                ack(MavMissionResult::MAV_MISSION_NO_SPACE)
            }
            MavMessage::MISSION_COUNT(c) if c.count == 0 => {
                self.download = None;
                self.store(Vec::new());
                ack(MavMissionResult::MAV_MISSION_ACCEPTED)
            }
            MavMessage::MISSION_COUNT(c) => {
                self.download = Some((c.count, Vec::new()));
                request(0)
            }
            MavMessage::MISSION_ITEM_INT(it) => {
                let Some((count, got)) = self.download.as_mut() else {
                    // The acknowledgement of the last item was lost: it comes again.
                    let again = self.items.len().checked_sub(1) == Some(usize::from(it.seq));
                    return again.then(|| ack(MavMissionResult::MAV_MISSION_ACCEPTED)).flatten();
                };
                let next = got.len() as u16;
                if it.seq != next {
                    return request(next);
                }
                let positioned = flies_to(it.command) || sets_altitude(it.command);
                if positioned && it.frame != MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT {
                    self.download = None;
                    return ack(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME);
                }
                got.push(it.clone());
                if got.len() < usize::from(*count) {
                    return request(next + 1);
                }
                let items = std::mem::take(got);
                self.download = None;
                self.store(items);
                ack(MavMissionResult::MAV_MISSION_ACCEPTED)
            }
            MavMessage::MISSION_REQUEST_LIST(_) => Some(MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count: self.items.len() as u16,
                target_system: peer.0,
                target_component: peer.1,
            })),
            MavMessage::MISSION_REQUEST_INT(r) => match self.items.get(usize::from(r.seq)) {
                Some(it) => {
                    if usize::from(r.seq) + 1 == self.items.len() {
                        self.uploads += 1;
                    }
                    // PX4 reports positions in the `_INT` frames MAVLink has since deprecated.
                    #[allow(deprecated)]
                    let frame = match it.frame {
                        MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                        f => f,
                    };
                    Some(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                        target_system: peer.0,
                        target_component: peer.1,
                        frame,
                        current: u8::from(r.seq == self.current),
                        ..it.clone()
                    }))
                }
                None => ack(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
            },
            _ => None,
        }
    }

    fn store(&mut self, items: Vec<MISSION_ITEM_INT_DATA>) {
        if !items.is_empty() {
            self.downloads += 1;
        }
        self.items = items;
        self.current = 0;
        self.finished = false;
        self.anchor = None;
    }

    /// Where the current item takes the vehicle (fleet ENU), with it at `at` now.
    pub(crate) fn target_enu_m(&self, at: Vector3<f64>) -> Option<Vector3<f64>> {
        let it = self.items.get(usize::from(self.current))?;
        let anchor = self.anchor.unwrap_or(at);
        let height = self.origin_enu_m.z + f64::from(it.z);
        let position = || {
            let p = self.datum.to_enu(f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7, 0.0);
            Vector3::new(p.x, p.y, height)
        };
        Some(match it.command {
            MavCmd::MAV_CMD_NAV_TAKEOFF | MavCmd::MAV_CMD_NAV_VTOL_TAKEOFF => Vector3::new(anchor.x, anchor.y, height),
            MavCmd::MAV_CMD_NAV_LAND | MavCmd::MAV_CMD_NAV_VTOL_LAND => {
                let p = position();
                Vector3::new(p.x, p.y, self.origin_enu_m.z)
            }
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => Vector3::new(self.origin_enu_m.x, self.origin_enu_m.y, anchor.z),
            MavCmd::MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT => Vector3::new(anchor.x, anchor.y, height),
            c if flies_to(c) => position(),
            _ => at,
        })
    }

    /// The vehicle is at `at` (flying the mission): advance past every item it has reached.
    pub(crate) fn advance(&mut self, at: Vector3<f64>) {
        self.anchor.get_or_insert(at);
        while !self.finished {
            let Some(it) = self.items.get(usize::from(self.current)).cloned() else { return };
            let Some(target) = self.target_enu_m(at) else { return };
            let radius = match it.command {
                MavCmd::MAV_CMD_NAV_WAYPOINT if it.param2 > 0.0 => f64::from(it.param2),
                _ => self.acceptance_radius_m,
            };
            let horizontal = (target.x - at.x).hypot(target.y - at.y);
            let done = horizontal <= radius && (target.z - at.z).abs() <= ALTITUDE_ACCEPTANCE_M;
            if !done {
                return;
            }
            self.reached.push(self.current);
            if usize::from(self.current) + 1 < self.items.len() {
                self.current += 1;
                self.anchor = Some(at);
            } else {
                self.finished = true;
            }
        }
    }
}
