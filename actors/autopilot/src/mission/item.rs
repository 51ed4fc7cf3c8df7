//! A mission as the autopilot receives it: MISSION_ITEM_INT's fields, checked once, in order.

use mavlink::dialects::common::{MavCmd, MavFrame, MavMessage, MISSION_ITEM_INT_DATA};
use num_traits::FromPrimitive;

/// Most items a mission may have (MISSION_COUNT is a u16).
pub const MAX_ITEMS: usize = u16::MAX as usize;

/// One mission item.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// The command.
    pub command: MavCmd,
    /// The coordinate frame (MAV_FRAME_GLOBAL_RELATIVE_ALT for every item with a position).
    pub frame: MavFrame,
    /// Parameters 1–4 (NaN: the autopilot's default).
    pub params: [f32; 4],
    /// Latitude × 1e7 (parameter 5 for commands without a position).
    pub x: i32,
    /// Longitude × 1e7 (parameter 6 for commands without a position).
    pub y: i32,
    /// Altitude above the take-off point, metres (parameter 7 for commands without a
    /// position).
    pub z: f32,
    /// Go on to the next item when this one is done.
    pub autocontinue: bool,
}

impl MissionItem {
    /// The MISSION_ITEM_INT carrying this item as number `seq` to `target` (system,
    /// component).
    pub fn message(&self, seq: u16, target: (u8, u8)) -> MavMessage {
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: self.params[0],
            param2: self.params[1],
            param3: self.params[2],
            param4: self.params[3],
            x: self.x,
            y: self.y,
            z: self.z,
            seq,
            command: self.command,
            target_system: target.0,
            target_component: target.1,
            frame: self.frame,
            current: u8::from(seq == 0),
            autocontinue: u8::from(self.autocontinue),
        })
    }
}

/// A checked, non-empty mission.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    items: Vec<MissionItem>,
}

/// Why a list of items is not a mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum MissionSizeError {
    /// No items.
    #[error("the mission has no items")]
    Empty,
    /// More than [`MAX_ITEMS`].
    #[error("{0} items, more than the {MAX_ITEMS} a mission may have")]
    TooMany(usize),
}

impl Mission {
    /// The mission of `items`, in flight order.
    pub fn new(items: Vec<MissionItem>) -> Result<Self, MissionSizeError> {
        match items.len() {
            0 => Err(MissionSizeError::Empty),
            n if n > MAX_ITEMS => Err(MissionSizeError::TooMany(n)),
            _ => Ok(Self { items }),
        }
    }

    /// The items, in flight order.
    pub fn items(&self) -> &[MissionItem] {
        &self.items
    }

    /// How many items (MISSION_COUNT).
    pub fn count(&self) -> u16 {
        // `new` bounds the length.
        self.items.len() as u16
    }

    /// Item `seq`, if there is one.
    pub fn item(&self, seq: u16) -> Option<&MissionItem> {
        self.items.get(usize::from(seq))
    }

    /// The number of the last navigation item: once it is reached, the survey is flown.
    pub fn last_nav_seq(&self) -> u16 {
        self.items.iter().rposition(|i| is_nav(i.command)).unwrap_or(self.items.len() - 1) as u16
    }
}

/// The MAVLink common command numbered `n`, if there is one.
pub fn command(n: u16) -> Option<MavCmd> {
    MavCmd::from_u32(u32::from(n))
}

/// The MAVLink frame numbered `n`, if there is one.
pub fn frame(n: u8) -> Option<MavFrame> {
    MavFrame::from_u8(n)
}

/// A navigation command (below MAV_CMD_NAV_LAST): the vehicle does something there.
pub fn is_nav(c: MavCmd) -> bool {
    (c as u32) < MavCmd::MAV_CMD_NAV_LAST as u32
}

/// Commands whose parameters 5 and 6 are where the vehicle flies (latitude, longitude).
pub fn flies_to(c: MavCmd) -> bool {
    use MavCmd::*;
    matches!(
        c,
        MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TURNS
            | MAV_CMD_NAV_LOITER_TIME
            | MAV_CMD_NAV_LAND
            | MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_NAV_LOITER_TO_ALT
            | MAV_CMD_NAV_SPLINE_WAYPOINT
            | MAV_CMD_NAV_VTOL_TAKEOFF
            | MAV_CMD_NAV_VTOL_LAND
            | MAV_CMD_NAV_PAYLOAD_PLACE
    )
}

/// Commands whose parameter 7 is the altitude the vehicle flies at.
pub fn sets_altitude(c: MavCmd) -> bool {
    use MavCmd::*;
    matches!(
        c,
        MAV_CMD_NAV_WAYPOINT
            | MAV_CMD_NAV_LOITER_UNLIM
            | MAV_CMD_NAV_LOITER_TURNS
            | MAV_CMD_NAV_LOITER_TIME
            | MAV_CMD_NAV_TAKEOFF
            | MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT
            | MAV_CMD_NAV_LOITER_TO_ALT
            | MAV_CMD_NAV_SPLINE_WAYPOINT
            | MAV_CMD_NAV_VTOL_TAKEOFF
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(command: MavCmd) -> MissionItem {
        MissionItem {
            command,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params: [0.0; 4],
            x: 0,
            y: 0,
            z: 15.0,
            autocontinue: true,
        }
    }

    #[test]
    fn numbers_commands_and_the_last_navigation_item() {
        assert_eq!(command(16), Some(MavCmd::MAV_CMD_NAV_WAYPOINT));
        assert_eq!(command(31_999), None);
        assert_eq!(frame(3), Some(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT));
        assert_eq!(frame(200), None);
        let m = Mission::new(vec![
            item(MavCmd::MAV_CMD_NAV_TAKEOFF),
            item(MavCmd::MAV_CMD_NAV_WAYPOINT),
            item(MavCmd::MAV_CMD_DO_SET_CAM_TRIGG_DIST),
        ])
        .unwrap();
        assert_eq!((m.count(), m.last_nav_seq()), (3, 1));
        assert_eq!(Mission::new(Vec::new()), Err(MissionSizeError::Empty));
        let MavMessage::MISSION_ITEM_INT(msg) = m.items()[1].message(1, (7, 1)) else { unreachable!() };
        assert_eq!((msg.seq, msg.target_system, msg.current, msg.autocontinue), (1, 7, 0, 1));
    }
}
