//! What the UAV's safe state sends to PX4: a pure step from what PX4 says it is doing (its
//! HEARTBEAT's custom mode) and where the companion's low-battery return is, to the frames
//! to send. The blocking MAVLink shell around it is [`crate::hold`].
//!
//! Hold position (AUTO.LOITER, commanded once a second) is the safe state of a UAV whose
//! software gave up, except when the aircraft is on its way home or down:
//!
//! * PX4 reports AUTO.RTL or AUTO.LAND (the companion's return, PX4's own battery
//!   failsafe, or the pilot), or the companion's return to launch was accepted: nothing is
//!   commanded, only our heartbeat goes on. Loitering would keep a nearly empty aircraft
//!   in the air.
//! * The companion was commanding its return and PX4 had not accepted it yet: the hold
//!   goes on asking for it (MAV_CMD_NAV_RETURN_TO_LAUNCH, once a second) until PX4 reports
//!   AUTO.RTL or AUTO.LAND, then commands nothing.
//! * Once a return has been seen, the hold never commands loiter again while it holds,
//!   even when PX4 leaves the return mode (noted once): PX4 leaves AUTO.RTL only to land,
//!   to disarm on the ground, or because a pilot or a ground station chose another mode,
//!   and a loiter command every second would fight that pilot.
//! * Otherwise it commands loiter as soon as a heartbeat says PX4 is not returning; with no
//!   heartbeat at all it waits [`BLIND_AFTER_US`] first (PX4 sends one a second), then
//!   commands loiter without knowing the mode (the link may only be deaf one way).

use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavState, MavType, COMMAND_LONG_DATA, HEARTBEAT_DATA,
};
use mavlink::MavHeader;

use crate::battery::{is_returning_or_landing, ReturnState};
use crate::mission::controller::PX4_MAIN_MODE_AUTO;

/// PX4's AUTO sub-mode LOITER (px4_custom_mode.h).
pub const PX4_AUTO_SUB_MODE_LOITER: u32 = 3;

/// How long the hold waits for PX4's first heartbeat before it commands loiter blind,
/// microseconds.
pub const BLIND_AFTER_US: u64 = 3_000_000;

/// How often the hold sends its heartbeat and its command, microseconds.
pub const SEND_PERIOD_US: u64 = 1_000_000;

/// What PX4's newest heartbeat says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Px4Mode {
    /// MAV_MODE_FLAG_SAFETY_ARMED.
    pub armed: bool,
    /// PX4's custom mode (main mode in bits 16..24, sub-mode in 24..32).
    pub custom_mode: u32,
}

impl Px4Mode {
    /// PX4 flies home or lands (AUTO.RTL, AUTO.LAND).
    pub fn returns(self) -> bool {
        is_returning_or_landing(self.custom_mode)
    }
}

/// What the hold does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldAction {
    /// No heartbeat from PX4 yet: our heartbeat only, for up to [`BLIND_AFTER_US`].
    Listening,
    /// AUTO.LOITER, commanded once a second.
    Loiter,
    /// The companion's return, not accepted yet: MAV_CMD_NAV_RETURN_TO_LAUNCH once a second.
    CommandReturn,
    /// PX4 returns or lands (or did): nothing is commanded.
    LeaveReturn,
}

/// Why the hold leaves PX4's return alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReturnSeen {
    /// PX4's heartbeat shows AUTO.RTL or AUTO.LAND (this custom mode).
    Px4Mode(u32),
    /// The companion's return to launch was accepted before the hold engaged.
    CompanionAccepted,
}

/// Something the shell logs, each at most once per engagement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldNote {
    /// Loiter is commanded from now on; `blind`: no heartbeat said what PX4 was doing.
    Loiter {
        /// No heartbeat was heard.
        blind: bool,
    },
    /// The companion's unaccepted return is asked for again.
    CommandReturn,
    /// Nothing is commanded from now on, for this reason.
    LeaveReturn(ReturnSeen),
    /// PX4 left its return for this custom mode; still nothing is commanded.
    Px4LeftReturn(u32),
}

/// The action for what is known now: `prev` the action so far, `px4` PX4's newest
/// heartbeat, `companion` the battery return's state, `waited` whether the hold has waited
/// [`BLIND_AFTER_US`] for a heartbeat.
pub fn decide(prev: HoldAction, px4: Option<Px4Mode>, companion: ReturnState, waited: bool) -> HoldAction {
    if prev == HoldAction::LeaveReturn || px4.is_some_and(Px4Mode::returns) || companion == ReturnState::Returning {
        return HoldAction::LeaveReturn;
    }
    if companion == ReturnState::Commanding || prev == HoldAction::CommandReturn {
        return HoldAction::CommandReturn;
    }
    if prev == HoldAction::Loiter || px4.is_some() || waited {
        HoldAction::Loiter
    } else {
        HoldAction::Listening
    }
}

/// The frames of one step and what to log.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HoldStep {
    /// To send to PX4, in order.
    pub messages: Vec<MavMessage>,
    /// To log (once).
    pub note: Option<HoldNote>,
}

/// The hold's decision, stepped by its shell: PX4's frames in ([`HoldDecision::on_message`]),
/// time and the companion's return state in ([`HoldDecision::step`]), frames out.
#[derive(Debug, Clone)]
pub struct HoldDecision {
    /// PX4's system and component; 0 = any (broadcast, the first autopilot heard).
    target: (u8, u8),
    engaged_us: u64,
    px4: Option<Px4Mode>,
    action: HoldAction,
    next_send_us: u64,
    left_return_noted: bool,
}

impl HoldDecision {
    /// A hold engaged at `engaged_us`, commanding `target` (system, component; 0 = any),
    /// knowing PX4's mode from `known` (the bridge's newest heartbeat, if it had one).
    pub fn new(target: (u8, u8), known: Option<Px4Mode>, engaged_us: u64) -> Self {
        Self {
            target,
            engaged_us,
            px4: known,
            action: HoldAction::Listening,
            next_send_us: engaged_us,
            left_return_noted: false,
        }
    }

    /// What it does now.
    pub fn action(&self) -> HoldAction {
        self.action
    }

    /// PX4's mode as the hold knows it.
    pub fn px4(&self) -> Option<Px4Mode> {
        self.px4
    }

    /// A verified frame from the link: PX4's heartbeats are kept (an autopilot's, from the
    /// target system and component; a ground station's or a companion's are not).
    pub fn on_message(&mut self, header: &MavHeader, msg: &MavMessage) {
        let MavMessage::HEARTBEAT(hb) = msg else { return };
        let (sys, comp) = self.target;
        let from_target =
            (sys == 0 || header.system_id == u32::from(sys)) && (comp == 0 || header.component_id == comp);
        let autopilot = hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID && hb.mavtype != MavType::MAV_TYPE_GCS;
        if from_target && autopilot {
            let armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
            self.px4 = Some(Px4Mode { armed, custom_mode: hb.custom_mode });
        }
    }

    /// One step at `now_us` with the companion's battery return in `companion`: the
    /// heartbeat and the command once a second, and at once when the action changes.
    pub fn step(&mut self, now_us: u64, companion: ReturnState) -> HoldStep {
        let waited = now_us.saturating_sub(self.engaged_us) >= BLIND_AFTER_US;
        let prev = self.action;
        let action = decide(prev, self.px4, companion, waited);
        self.action = action;
        let note = if action != prev {
            match action {
                HoldAction::Listening => None,
                HoldAction::Loiter => Some(HoldNote::Loiter { blind: self.px4.is_none() }),
                HoldAction::CommandReturn => Some(HoldNote::CommandReturn),
                HoldAction::LeaveReturn => Some(HoldNote::LeaveReturn(match self.px4 {
                    Some(p) if p.returns() => ReturnSeen::Px4Mode(p.custom_mode),
                    _ => ReturnSeen::CompanionAccepted,
                })),
            }
        } else {
            match (action, self.px4) {
                (HoldAction::LeaveReturn, Some(p)) if !p.returns() && !self.left_return_noted => {
                    self.left_return_noted = true;
                    Some(HoldNote::Px4LeftReturn(p.custom_mode))
                }
                _ => None,
            }
        };
        let mut messages = Vec::new();
        if action != prev || now_us >= self.next_send_us {
            self.next_send_us = now_us + SEND_PERIOD_US;
            messages.push(heartbeat());
            match action {
                HoldAction::Loiter => messages.push(loiter(self.target)),
                HoldAction::CommandReturn => messages.push(return_to_launch(self.target)),
                HoldAction::Listening | HoldAction::LeaveReturn => {}
            }
        }
        HoldStep { messages, note }
    }
}

/// Our heartbeat while the hold holds: an onboard controller in MAV_STATE_CRITICAL.
pub fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_CRITICAL,
        mavlink_version: 3,
    })
}

fn command(target: (u8, u8), command: MavCmd, params: [f32; 3]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command,
        target_system: target.0,
        target_component: target.1,
        confirmation: 0,
    })
}

/// MAV_CMD_DO_SET_MODE to PX4 AUTO.LOITER, to `target` (system, component).
pub fn loiter(target: (u8, u8)) -> MavMessage {
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    command(target, MavCmd::MAV_CMD_DO_SET_MODE, [custom, PX4_MAIN_MODE_AUTO as f32, PX4_AUTO_SUB_MODE_LOITER as f32])
}

/// MAV_CMD_NAV_RETURN_TO_LAUNCH, to `target` (system, component).
pub fn return_to_launch(target: (u8, u8)) -> MavMessage {
    command(target, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 3])
}

/// Whether `msg` is the loiter command.
pub fn is_loiter(msg: &MavMessage) -> bool {
    matches!(msg, MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_DO_SET_MODE
        && c.param2 == PX4_MAIN_MODE_AUTO as f32
        && c.param3 == PX4_AUTO_SUB_MODE_LOITER as f32)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::battery::{PX4_AUTO_SUB_MODE_LAND, PX4_AUTO_SUB_MODE_RTL};
    use crate::mission::controller::PX4_AUTO_SUB_MODE_MISSION;

    const S: u64 = 1_000_000;
    const T0: u64 = 50 * S;
    const RTL: u32 = (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_RTL << 24);
    const LAND: u32 = (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_LAND << 24);
    const MISSION: u32 = (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_MISSION << 24);
    const POSCTL: u32 = 3 << 16;

    fn armed(custom_mode: u32) -> Option<Px4Mode> {
        Some(Px4Mode { armed: true, custom_mode })
    }

    /// An armed PX4's heartbeat in `custom_mode` from `system_id`.
    pub(crate) fn px4_heartbeat(system_id: u32, custom_mode: u32) -> (MavHeader, MavMessage) {
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        (MavHeader { system_id, component_id: 1, sequence: 0 }, msg)
    }

    fn kinds(step: &HoldStep) -> Vec<&'static str> {
        step.messages
            .iter()
            .map(|m| match m {
                MavMessage::HEARTBEAT(_) => "heartbeat",
                m if is_loiter(m) => "loiter",
                MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => "rtl",
                _ => "other",
            })
            .collect()
    }

    #[test]
    fn the_decision_never_loiters_over_a_return() {
        use HoldAction::*;
        use ReturnState::*;
        for px4 in [armed(RTL), armed(LAND), Some(Px4Mode { armed: false, custom_mode: RTL })] {
            for companion in [Normal, Dipping, Commanding, Returning, LowOnGround] {
                for prev in [Listening, Loiter, CommandReturn, LeaveReturn] {
                    assert_eq!(decide(prev, px4, companion, true), LeaveReturn, "{px4:?} {companion:?} {prev:?}");
                }
            }
        }
        // The companion's accepted return, whatever PX4's last heartbeat said (or none).
        for px4 in [None, armed(MISSION), armed(POSCTL)] {
            assert_eq!(decide(Listening, px4, Returning, false), LeaveReturn);
            assert_eq!(decide(Loiter, px4, Returning, true), LeaveReturn);
        }
        // Once seen, for good: PX4 out of the return (a pilot, or landed) is not loitered.
        for px4 in [None, armed(MISSION), armed(POSCTL)] {
            assert_eq!(decide(LeaveReturn, px4, Normal, true), LeaveReturn);
        }
        // The companion's unaccepted return is asked for again, not loitered.
        assert_eq!(decide(Listening, armed(MISSION), Commanding, false), CommandReturn);
        assert_eq!(decide(CommandReturn, armed(MISSION), Commanding, true), CommandReturn);
        // Otherwise: loiter on a heartbeat, or blind after the wait.
        assert_eq!(decide(Listening, armed(MISSION), Normal, false), Loiter);
        assert_eq!(decide(Listening, armed(MISSION), Dipping, false), Loiter);
        assert_eq!(decide(Listening, None, Normal, false), Listening);
        assert_eq!(decide(Listening, None, Normal, true), Loiter);
        assert_eq!(decide(Loiter, None, Normal, true), Loiter);
    }

    #[test]
    fn it_loiters_once_a_second_until_px4_returns_then_only_beats() {
        let mut h = HoldDecision::new((1, 1), armed(MISSION), T0);
        let first = h.step(T0, ReturnState::Normal);
        assert_eq!((kinds(&first), first.note), (vec!["heartbeat", "loiter"], Some(HoldNote::Loiter { blind: false })));
        assert!(h.step(T0 + S / 2, ReturnState::Normal).messages.is_empty());
        assert_eq!(kinds(&h.step(T0 + S, ReturnState::Normal)), ["heartbeat", "loiter"]);
        // PX4's battery failsafe: the next step gives way at once, and says why, once.
        let (header, hb) = px4_heartbeat(1, RTL);
        h.on_message(&header, &hb);
        let gave_way = h.step(T0 + S + S / 4, ReturnState::Normal);
        assert_eq!(kinds(&gave_way), ["heartbeat"]);
        assert_eq!(gave_way.note, Some(HoldNote::LeaveReturn(ReturnSeen::Px4Mode(RTL))));
        for k in 2..10 {
            let s = h.step(T0 + k * S + S / 4, ReturnState::Normal);
            assert_eq!((kinds(&s), s.note), (vec!["heartbeat"], None));
        }
        // PX4 lands, then a pilot takes it to POSCTL: noted once, still nothing commanded.
        let (header, hb) = px4_heartbeat(1, LAND);
        h.on_message(&header, &hb);
        assert_eq!(h.step(T0 + 11 * S, ReturnState::Normal).note, None);
        let (header, hb) = px4_heartbeat(1, POSCTL);
        h.on_message(&header, &hb);
        let left = h.step(T0 + 12 * S, ReturnState::Normal);
        assert_eq!((kinds(&left), left.note), (vec!["heartbeat"], Some(HoldNote::Px4LeftReturn(POSCTL))));
        let later = h.step(T0 + 13 * S, ReturnState::Normal);
        assert_eq!((kinds(&later), later.note), (vec!["heartbeat"], None));
        assert_eq!(h.action(), HoldAction::LeaveReturn);
    }

    #[test]
    fn the_companions_return_is_left_alone_or_asked_for_again() {
        let mut accepted = HoldDecision::new((1, 1), armed(MISSION), T0);
        let s = accepted.step(T0, ReturnState::Returning);
        assert_eq!(
            (kinds(&s), s.note),
            (vec!["heartbeat"], Some(HoldNote::LeaveReturn(ReturnSeen::CompanionAccepted)))
        );
        let mut pending = HoldDecision::new((1, 1), armed(MISSION), T0);
        let s = pending.step(T0, ReturnState::Commanding);
        assert_eq!((kinds(&s), s.note), (vec!["heartbeat", "rtl"], Some(HoldNote::CommandReturn)));
        assert_eq!(kinds(&pending.step(T0 + S, ReturnState::Commanding)), ["heartbeat", "rtl"]);
        let (header, hb) = px4_heartbeat(1, RTL);
        pending.on_message(&header, &hb);
        assert_eq!(kinds(&pending.step(T0 + 2 * S, ReturnState::Commanding)), ["heartbeat"]);
        assert_eq!(pending.action(), HoldAction::LeaveReturn);
    }

    #[test]
    fn without_a_heartbeat_it_waits_then_loiters_blind_and_other_systems_are_not_px4() {
        let mut h = HoldDecision::new((1, 1), None, T0);
        let s = h.step(T0, ReturnState::Normal);
        assert_eq!((kinds(&s), s.note), (vec!["heartbeat"], None));
        // Another vehicle's PX4 and a ground station say nothing about ours.
        let (header, hb) = px4_heartbeat(2, RTL);
        h.on_message(&header, &hb);
        let gcs = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: RTL,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..HEARTBEAT_DATA::default()
        });
        h.on_message(&MavHeader { system_id: 1, component_id: 1, sequence: 0 }, &gcs);
        assert_eq!(h.px4(), None);
        assert_eq!(kinds(&h.step(T0 + S, ReturnState::Normal)), ["heartbeat"]);
        let blind = h.step(T0 + BLIND_AFTER_US, ReturnState::Normal);
        assert_eq!((kinds(&blind), blind.note), (vec!["heartbeat", "loiter"], Some(HoldNote::Loiter { blind: true })));
        // A heartbeat heard during the wait decides at once.
        let mut h = HoldDecision::new((1, 1), None, T0);
        h.step(T0, ReturnState::Normal);
        let (header, hb) = px4_heartbeat(1, MISSION);
        h.on_message(&header, &hb);
        assert_eq!(kinds(&h.step(T0 + S / 4, ReturnState::Normal)), ["heartbeat", "loiter"]);
        // Broadcast target (0): the first autopilot's heartbeat counts.
        let mut any = HoldDecision::new((0, 0), None, T0);
        let (header, hb) = px4_heartbeat(7, LAND);
        any.on_message(&header, &hb);
        assert_eq!(any.step(T0, ReturnState::Normal).note, Some(HoldNote::LeaveReturn(ReturnSeen::Px4Mode(LAND))));
    }
}
