//! The goal searcher's mission, as a pure state machine: upload it, put PX4 in
//! AUTO.MISSION, (with `auto_arm`) arm, then follow PX4's progress.
//!
//! Once PX4 flies the mission it needs nothing more from us: the survey goes on if the
//! companion computer stops. So the controller never interrupts a mission PX4 is already
//! flying: when the first heartbeat shows PX4 armed in AUTO.MISSION (a restarted companion)
//! it reads PX4's mission back ([`crate::mission::readback`]) and compares it with ours.
//! Ours: it follows that flight from PX4's current item, uploading nothing. Another one: it
//! leaves that flight alone and flies nothing of ours (released). No answer to the
//! read-back: it follows the flight as if ours, since interrupting it is never the safe
//! choice. Mode and arm commands are resent every
//! `command_retry_s` until the heartbeat confirms them. If the pilot (or a PX4 failsafe)
//! takes the vehicle out of AUTO.MISSION or disarms it before the survey is flown, the
//! controller lets go for good, as the offboard controller does.

use mavlink::dialects::common::{MavCmd, MavMissionResult, MavResult};
use serde::Serialize;

use crate::mission::config::MissionConfig;
use crate::mission::item::Mission;
use crate::mission::readback::{Readback, ReadbackPhase, ReadbackSend};
use crate::mission::upload::{Upload, UploadPhase, UploadSend};
use mavlink::dialects::common::MISSION_ITEM_INT_DATA;

/// PX4's main mode AUTO, in bits 16..24 of custom_mode (px4_custom_mode.h).
pub const PX4_MAIN_MODE_AUTO: u32 = 4;
/// PX4's AUTO sub-mode MISSION, in bits 24..32 of custom_mode.
pub const PX4_AUTO_SUB_MODE_MISSION: u32 = 4;

/// Whether a heartbeat's custom mode is PX4 AUTO.MISSION.
pub fn is_auto_mission(custom_mode: u32) -> bool {
    (custom_mode >> 16) & 0xff == PX4_MAIN_MODE_AUTO && (custom_mode >> 24) & 0xff == PX4_AUTO_SUB_MODE_MISSION
}

/// Where the mission is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MissionPhase {
    /// No mission, or no autopilot heartbeat yet.
    Waiting,
    /// PX4 was already flying a mission when we connected: reading it back.
    Checking,
    /// Uploading.
    Uploading,
    /// Uploaded; asking for AUTO.MISSION.
    SettingMode,
    /// In AUTO.MISSION, not armed yet (armed by us with `auto_arm`, else by the pilot).
    AwaitingArm,
    /// PX4 is flying it.
    Flying,
    /// The last navigation item was reached.
    Complete,
    /// The pilot or a failsafe took over before it was complete: no more commands.
    Released,
    /// The upload failed (the status says why): nothing was flown.
    Failed,
}

/// What the vehicle's newest heartbeat says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Px4Heartbeat {
    /// MAV_MODE_FLAG_SAFETY_ARMED.
    pub armed: bool,
    /// Custom mode enabled and AUTO.MISSION.
    pub auto_mission: bool,
}

/// What to send.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionSend {
    /// A message of the upload.
    Upload(UploadSend),
    /// MAV_CMD_DO_SET_MODE to AUTO.MISSION.
    SetMissionMode,
    /// MAV_CMD_COMPONENT_ARM_DISARM, arm.
    Arm,
    /// A message of the read-back of PX4's mission.
    Readback(ReadbackSend),
}

/// The mission's state for the `autopilot` panel of `glide status`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionStatus {
    /// Where it is.
    pub state: MissionPhase,
    /// Items in the mission.
    pub items: u16,
    /// Items PX4 has requested so far.
    pub uploaded: u16,
    /// Upload messages sent again after a timeout.
    pub resends: u32,
    /// The item PX4 flies now (MISSION_CURRENT).
    pub current: Option<u16>,
    /// The last item PX4 reported reached (MISSION_ITEM_REACHED).
    pub reached: Option<u16>,
    /// PX4 was already flying our mission when we connected: it was not uploaded again.
    pub adopted: bool,
    /// What the read-back of the mission PX4 was flying when we connected found.
    pub found: Option<String>,
    /// Why the upload failed.
    pub failure: Option<String>,
    /// PX4's latest refusal of a mode or arm command.
    pub last_refusal: Option<String>,
}

/// The mission controller.
#[derive(Debug, Clone)]
pub struct MissionController {
    cfg: MissionConfig,
    mission: Option<Mission>,
    phase: MissionPhase,
    upload: Option<Upload>,
    readback: Option<Readback>,
    found: Option<String>,
    last_command_us: Option<u64>,
    current: Option<u16>,
    reached: Option<u16>,
    adopted: bool,
    last_refusal: Option<String>,
}

impl MissionController {
    /// A controller with `cfg`'s timing; it does nothing until given a mission.
    pub fn new(cfg: MissionConfig) -> Self {
        Self {
            cfg,
            mission: None,
            phase: MissionPhase::Waiting,
            upload: None,
            readback: None,
            found: None,
            last_command_us: None,
            current: None,
            reached: None,
            adopted: false,
            last_refusal: None,
        }
    }

    /// The mission to fly (before the link comes up; a later one is ignored once the
    /// upload has started).
    pub fn set_mission(&mut self, mission: Mission) {
        if self.phase == MissionPhase::Waiting {
            self.mission = Some(mission);
        }
    }

    /// The mission, once given.
    pub fn mission(&self) -> Option<&Mission> {
        self.mission.as_ref()
    }

    /// Where it is.
    pub fn phase(&self) -> MissionPhase {
        self.phase
    }

    /// The panel's view, when there is a mission.
    pub fn status(&self) -> Option<MissionStatus> {
        let mission = self.mission.as_ref()?;
        let failure = match self.upload.as_ref().map(Upload::phase) {
            Some(UploadPhase::Failed(e)) => Some(e.to_string()),
            _ => None,
        };
        Some(MissionStatus {
            state: self.phase,
            items: mission.count(),
            uploaded: self.upload.as_ref().map_or(0, Upload::items_sent),
            resends: self.upload.as_ref().map_or(0, Upload::resends),
            current: self.current,
            reached: self.reached,
            adopted: self.adopted,
            found: self.found.clone(),
            failure,
            last_refusal: self.last_refusal.clone(),
        })
    }

    fn flown(&self) -> bool {
        match (&self.mission, self.reached) {
            (Some(m), Some(r)) => r >= m.last_nav_seq(),
            _ => false,
        }
    }

    fn command_due(&mut self, now_us: u64) -> bool {
        let due =
            self.last_command_us.is_none_or(|t| now_us.saturating_sub(t) as f64 * 1e-6 >= self.cfg.command_retry_s);
        if due {
            self.last_command_us = Some(now_us);
        }
        due
    }

    /// PX4 asks for item `seq`.
    pub fn on_request(&mut self, seq: u16, now_us: u64) -> Option<MissionSend> {
        self.upload.as_mut()?.on_request(seq, now_us).map(MissionSend::Upload)
    }

    /// PX4's MISSION_ACK.
    pub fn on_ack(&mut self, result: MavMissionResult, now_us: u64) -> Option<MissionSend> {
        let send = self.upload.as_mut()?.on_ack(result, now_us).map(MissionSend::Upload);
        self.follow_upload();
        send
    }

    /// PX4's MISSION_COUNT (the read-back).
    pub fn on_px4_count(&mut self, count: u16, now_us: u64) -> Option<MissionSend> {
        let send = self.readback.as_mut()?.on_count(count, self.mission.as_ref()?, now_us);
        self.follow_readback();
        send.map(MissionSend::Readback)
    }

    /// PX4's MISSION_ITEM_INT (the read-back).
    pub fn on_px4_item(&mut self, item: &MISSION_ITEM_INT_DATA, now_us: u64) -> Option<MissionSend> {
        let send = self.readback.as_mut()?.on_item(item, self.mission.as_ref()?, now_us);
        self.follow_readback();
        send.map(MissionSend::Readback)
    }

    fn follow_readback(&mut self) {
        if self.phase != MissionPhase::Checking {
            return;
        }
        let found = match self.readback.as_ref().map(Readback::phase) {
            Some(ReadbackPhase::Same) => {
                tracing::warn!(current = ?self.current, "PX4 is flying our survey: following it, not uploading it again");
                self.adopted = true;
                self.phase = MissionPhase::Flying;
                "our mission".to_string()
            }
            Some(ReadbackPhase::Different(why)) => {
                tracing::warn!(%why, "PX4 is flying another mission: leaving it alone, ours is not uploaded");
                self.phase = MissionPhase::Released;
                format!("another mission ({why})")
            }
            Some(ReadbackPhase::NoAnswer(why)) => {
                tracing::warn!(%why, "PX4 does not answer the mission read-back: following its flight, not uploading");
                self.adopted = true;
                self.phase = MissionPhase::Flying;
                format!("no answer ({why})")
            }
            Some(ReadbackPhase::Reading) | None => return,
        };
        self.found = Some(found);
    }

    /// PX4's MISSION_CURRENT.
    pub fn on_current(&mut self, seq: u16) {
        if self.mission.is_some() {
            self.current = Some(seq);
        }
    }

    /// PX4's MISSION_ITEM_REACHED.
    pub fn on_reached(&mut self, seq: u16) {
        if self.mission.is_some() {
            self.reached = Some(self.reached.map_or(seq, |r| r.max(seq)));
            if self.phase == MissionPhase::Flying && self.flown() {
                tracing::info!(item = seq, "mission flown");
                self.phase = MissionPhase::Complete;
            }
        }
    }

    /// PX4's COMMAND_ACK: a refused mode or arm command is kept for the status.
    pub fn on_command_ack(&mut self, command: MavCmd, result: MavResult) {
        let ours = matches!(command, MavCmd::MAV_CMD_DO_SET_MODE | MavCmd::MAV_CMD_COMPONENT_ARM_DISARM);
        let asking = matches!(self.phase, MissionPhase::SettingMode | MissionPhase::AwaitingArm);
        if ours && asking && result != MavResult::MAV_RESULT_ACCEPTED {
            let why = format!("{command:?}: {result:?}");
            if self.last_refusal.as_deref() != Some(why.as_str()) {
                tracing::warn!(%why, "PX4 refused a mission command; asking again");
            }
            self.last_refusal = Some(why);
        }
    }

    fn follow_upload(&mut self) {
        if self.phase != MissionPhase::Uploading {
            return;
        }
        match self.upload.as_ref().map(Upload::phase) {
            Some(UploadPhase::Done) => {
                tracing::info!(items = self.mission.as_ref().map_or(0, Mission::count), "mission uploaded");
                self.phase = MissionPhase::SettingMode;
                self.last_command_us = None;
            }
            Some(UploadPhase::Failed(e)) => {
                tracing::error!(%e, "mission upload failed: the survey is not flown");
                self.phase = MissionPhase::Failed;
            }
            _ => {}
        }
    }

    /// One step at `now_us`, given the newest heartbeat (`None` while the link is down).
    pub fn tick(&mut self, now_us: u64, heartbeat: Option<Px4Heartbeat>) -> Vec<MissionSend> {
        let mut out = Vec::new();
        let Some(mission) = &self.mission else { return out };
        let count = mission.count();
        if self.phase == MissionPhase::Waiting {
            match heartbeat {
                Some(hb) if hb.armed && hb.auto_mission => {
                    tracing::info!("PX4 is already flying a mission: reading it back");
                    let mut readback = Readback::new(self.cfg.item_timeout_s, self.cfg.max_retries);
                    out.extend(readback.start(now_us).map(MissionSend::Readback));
                    self.readback = Some(readback);
                    self.phase = MissionPhase::Checking;
                    return out;
                }
                Some(_) => {
                    let mut upload =
                        Upload::new(count, self.cfg.clear_first, self.cfg.item_timeout_s, self.cfg.max_retries);
                    out.extend(upload.start(now_us).map(MissionSend::Upload));
                    self.upload = Some(upload);
                    self.phase = MissionPhase::Uploading;
                    return out;
                }
                None => return out,
            }
        }
        if self.phase == MissionPhase::Checking {
            if let Some(r) = self.readback.as_mut() {
                out.extend(r.tick(now_us).map(MissionSend::Readback));
            }
            self.follow_readback();
        }
        if self.phase == MissionPhase::Uploading {
            if let Some(u) = self.upload.as_mut() {
                out.extend(u.tick(now_us).map(MissionSend::Upload));
            }
            self.follow_upload();
        }
        let Some(hb) = heartbeat else { return out };
        if self.phase == MissionPhase::SettingMode && hb.auto_mission {
            self.phase = MissionPhase::AwaitingArm;
            self.last_command_us = None;
        }
        if self.phase == MissionPhase::AwaitingArm {
            if !hb.auto_mission {
                tracing::warn!("PX4 left AUTO.MISSION before arming: released to the pilot");
                self.phase = MissionPhase::Released;
            } else if hb.armed {
                tracing::info!("PX4 flies the mission");
                self.phase = MissionPhase::Flying;
            }
        }
        if self.phase == MissionPhase::Flying && self.flown() {
            self.phase = MissionPhase::Complete;
        }
        if self.phase == MissionPhase::Flying && !(hb.auto_mission && hb.armed) {
            tracing::warn!(reached = ?self.reached, "PX4 left the mission before it was flown: released");
            self.phase = MissionPhase::Released;
        }
        let wanted = match self.phase {
            MissionPhase::SettingMode => Some(MissionSend::SetMissionMode),
            MissionPhase::AwaitingArm if self.cfg.auto_arm => Some(MissionSend::Arm),
            _ => None,
        };
        if let Some(send) = wanted.filter(|_| self.command_due(now_us)) {
            out.push(send);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::item::MissionItem;
    use mavlink::dialects::common::{MavFrame, MavMessage};
    use MavMissionResult::MAV_MISSION_ACCEPTED;

    fn mission(n: usize) -> Mission {
        let wp = MissionItem {
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            params: [0.0; 4],
            x: 0,
            y: 0,
            z: 15.0,
            autocontinue: true,
        };
        Mission::new(vec![wp; n]).unwrap()
    }

    fn hb(armed: bool, auto_mission: bool) -> Option<Px4Heartbeat> {
        Some(Px4Heartbeat { armed, auto_mission })
    }

    fn uploaded(auto_arm: bool) -> MissionController {
        let mut c = MissionController::new(MissionConfig { enabled: true, auto_arm, ..Default::default() });
        c.set_mission(mission(2));
        assert_eq!(c.tick(0, None), vec![], "no heartbeat: nothing");
        assert_eq!(c.tick(10, hb(false, false)), vec![MissionSend::Upload(UploadSend::Count(2))]);
        c.on_request(0, 20);
        c.on_request(1, 30);
        c.on_ack(MAV_MISSION_ACCEPTED, 40);
        assert_eq!(c.phase(), MissionPhase::SettingMode);
        c
    }

    #[test]
    fn upload_then_mode_then_arm_then_progress() {
        let mut c = uploaded(true);
        assert_eq!(c.tick(50, hb(false, false)), vec![MissionSend::SetMissionMode]);
        assert_eq!(c.tick(500_000, hb(false, false)), vec![], "retry waits");
        c.on_command_ack(MavCmd::MAV_CMD_DO_SET_MODE, MavResult::MAV_RESULT_DENIED);
        assert_eq!(c.tick(1_000_050, hb(false, false)), vec![MissionSend::SetMissionMode]);
        assert_eq!(c.tick(1_100_000, hb(false, true)), vec![MissionSend::Arm]);
        assert_eq!(c.tick(1_200_000, hb(true, true)), vec![]);
        assert_eq!(c.phase(), MissionPhase::Flying);
        c.on_current(1);
        c.on_reached(0);
        assert_eq!(c.phase(), MissionPhase::Flying);
        c.on_reached(1);
        assert_eq!(c.phase(), MissionPhase::Complete);
        let s = c.status().unwrap();
        assert_eq!((s.items, s.uploaded, s.current, s.reached), (2, 2, Some(1), Some(1)));
        assert_eq!(s.last_refusal.as_deref(), Some("MAV_CMD_DO_SET_MODE: MAV_RESULT_DENIED"));
        // PX4 holding or landing after the survey changes nothing.
        assert_eq!(c.tick(2_000_000, hb(false, false)), vec![]);
        assert_eq!(c.phase(), MissionPhase::Complete);
    }

    #[test]
    fn without_auto_arm_the_pilot_arms_and_a_mode_change_releases() {
        let mut c = uploaded(false);
        c.tick(50, hb(false, false));
        for k in 1..30 {
            assert_eq!(c.tick(k * 100_000, hb(false, true)), vec![], "never arms itself");
        }
        c.tick(3_100_000, hb(true, true));
        assert_eq!(c.phase(), MissionPhase::Flying);
        c.on_reached(0);
        c.tick(3_200_000, hb(true, false));
        assert_eq!(c.phase(), MissionPhase::Released);
        assert_eq!(c.tick(9_000_000, hb(true, false)), vec![], "released for good");
    }

    #[test]
    fn a_mission_px4_already_flies_is_read_back_and_adopted_when_ours() {
        let mut c = MissionController::new(MissionConfig { enabled: true, ..Default::default() });
        let m = mission(2);
        c.set_mission(m.clone());
        assert_eq!(c.tick(0, hb(true, true)), vec![MissionSend::Readback(ReadbackSend::RequestList)]);
        assert_eq!(c.phase(), MissionPhase::Checking);
        assert_eq!(c.tick(10, hb(true, true)), vec![], "nothing uploaded, no command while checking");
        assert_eq!(c.on_px4_count(2, 20), Some(MissionSend::Readback(ReadbackSend::RequestItem(0))));
        for seq in 0..2u16 {
            let MavMessage::MISSION_ITEM_INT(item) = m.items()[usize::from(seq)].message(seq, (1, 191)) else {
                unreachable!()
            };
            let want = if seq == 0 { ReadbackSend::RequestItem(1) } else { ReadbackSend::Ack };
            assert_eq!(c.on_px4_item(&item, 30 + u64::from(seq)), Some(MissionSend::Readback(want)));
        }
        c.on_current(1);
        assert_eq!(c.phase(), MissionPhase::Flying);
        assert_eq!(c.tick(100, hb(true, true)), vec![]);
        let s = c.status().unwrap();
        assert!(s.adopted);
        assert_eq!((s.found.as_deref(), s.current, s.uploaded), (Some("our mission"), Some(1), 0));
    }

    #[test]
    fn another_mission_px4_flies_is_left_alone_and_silence_is_followed() {
        let mut c = MissionController::new(MissionConfig { enabled: true, ..Default::default() });
        c.set_mission(mission(2));
        c.tick(0, hb(true, true));
        assert_eq!(c.on_px4_count(7, 10), Some(MissionSend::Readback(ReadbackSend::Ack)));
        assert_eq!(c.phase(), MissionPhase::Released);
        assert_eq!(c.tick(1_000_000, hb(true, true)), vec![], "never uploaded, never commanded");
        let s = c.status().unwrap();
        assert!(!s.adopted);
        assert_eq!(s.found.as_deref(), Some("another mission (7 items, ours has 2)"));
        // No answer at all: the flight is followed as it is.
        let cfg = MissionConfig { enabled: true, ..Default::default() };
        let (timeout_us, retries) = ((cfg.item_timeout_s * 1e6) as u64, u64::from(cfg.max_retries));
        let mut c = MissionController::new(cfg);
        c.set_mission(mission(2));
        c.tick(0, hb(true, true));
        let mut asked = 1;
        for k in 1..=retries + 1 {
            asked += c.tick(k * timeout_us, hb(true, true)).len();
        }
        assert_eq!((asked as u64, c.phase()), (retries + 1, MissionPhase::Flying));
        assert!(c.status().unwrap().found.unwrap().starts_with("no answer"));
    }
}
