//! The low-battery return, in lock-step between the bridge's core and the simulated PX4:
//! the simulated battery drains while the survey is flown; the companion commands return
//! to launch once below `return_at_percent`, and PX4 flies home, lands and disarms; with
//! the companion gone, PX4's own critical-battery failsafe does the same. When the
//! supervision tree escalates meanwhile, the UAV's safe state (hold position) leaves a
//! return in progress alone.

use glide_autopilot::codec;
use glide_autopilot::geodesy::FleetDatum;
use glide_autopilot::hold_decision::{is_loiter, HoldAction, HoldDecision, Px4Mode as HeldMode};
use glide_autopilot::mavlink_common::{MavCmd, MavMessage};
use glide_autopilot::mission::build::survey;
use glide_autopilot::mission::{Mission, MissionConfig, MissionPhase};
use glide_autopilot::offboard::OffboardPhase;
use glide_autopilot::sim::{Px4Mode, ReturnPhase, SimBatteryConfig, SimPose, SimPx4, SimPx4Config};
use glide_autopilot::OffboardConfig;
use glide_autopilot::{AutopilotConfig, AutopilotCore, BatteryConfig, ReturnState};
use glide_messages::wire::ScoutTask;
use glide_messages::{Area, Meta, Point2, VehicleId};
use glide_params::Datum;
use mavlink::MavHeader;
use nalgebra::{UnitQuaternion, Vector3};

const STEP_US: u64 = 50_000;
const T0: u64 = 1_000_000_000;

fn decode(bytes: &[u8]) -> Vec<MavMessage> {
    codec::split_frames(bytes).iter().filter_map(|r| codec::accept(r, None).ok()).map(|(_, m)| m).collect()
}

/// The survey over a 60 × 40 m field at 10 m, from a take-off point at (5, 5).
fn field_mission() -> Mission {
    let field = Area::rectangle(Point2::new(0.0, 0.0), Point2::new(60.0, 40.0)).unwrap();
    let cfg = MissionConfig { enabled: true, altitude_m: 10.0, ..Default::default() };
    survey(&field, &cfg, 90f64.to_radians(), &FleetDatum::new(&Datum::default())).unwrap()
}

const HOME: Vector3<f64> = Vector3::new(5.0, 5.0, 0.0);

struct Rig {
    core: AutopilotCore,
    px4: SimPx4,
    now: u64,
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    /// The scout's task, given to the bridge at every step.
    task: Option<ScoutTask>,
    /// The companion is running (killed: its frames stop, PX4's reach nobody).
    companion: bool,
    /// Every message with its companion time: from PX4 (`true`) or to it.
    log: Vec<(u64, bool, MavMessage)>,
    /// The safe state, once the tree escalated (the companion's actors are stopped then).
    hold: Option<HoldDecision>,
}

impl Rig {
    /// The goal searcher flying the survey as a PX4 mission.
    fn new(battery: SimBatteryConfig, return_at: BatteryConfig) -> Self {
        let cfg = AutopilotConfig {
            mission: MissionConfig { enabled: true, auto_arm: true, ..Default::default() },
            battery: return_at,
            ..Default::default()
        };
        let mut rig = Self::with(cfg, battery);
        rig.core.set_mission(field_mission());
        rig
    }

    /// The scout flying offboard to a task 60 m away.
    fn scout(battery: SimBatteryConfig) -> Self {
        let cfg = AutopilotConfig {
            offboard: OffboardConfig { enabled: true, auto_arm: true, ..Default::default() },
            ..Default::default()
        };
        let mut rig = Self::with(cfg, battery);
        rig.task = Some(ScoutTask {
            meta: Meta { source: VehicleId(1), boot_epoch: 1, seq: 1, stamp_us: 0 },
            scout: VehicleId(3),
            target: Point2::new(65.0, 5.0),
            altitude_m: 10.0,
            lead_offset_m: 15.0,
        });
        rig
    }

    fn with(cfg: AutopilotConfig, battery: SimBatteryConfig) -> Self {
        let core = AutopilotCore::new(cfg, &Datum::default(), None);
        let px4 = SimPx4::new(SimPx4Config { local_origin_enu_m: HOME, battery, ..Default::default() }, None);
        let (position, velocity) = (HOME, Vector3::zeros());
        Self { core, px4, now: T0, position, velocity, task: None, companion: true, log: Vec::new(), hold: None }
    }

    fn deliver_to_core(&mut self, frames: Vec<Vec<u8>>) {
        for f in frames {
            self.log.extend(decode(&f).into_iter().map(|m| (self.now, true, m)));
            if let Some(hold) = &mut self.hold {
                for (header, msg) in codec::split_frames(&f).iter().filter_map(|r| codec::accept(r, None).ok()) {
                    hold.on_message(&header, &msg);
                }
            }
            if self.companion {
                let back = self.core.handle_bytes(&f, self.now);
                self.deliver_to_px4(back);
            }
        }
    }

    fn deliver_to_px4(&mut self, frames: Vec<Vec<u8>>) {
        for f in frames {
            self.log.extend(decode(&f).into_iter().map(|m| (self.now, false, m)));
            let back = self.px4.receive(&f, self.now);
            self.deliver_to_core(back);
        }
    }

    /// One step: the airframe flies toward PX4's target (5 m/s, 1 m/s vertically), PX4
    /// sends its telemetry, the bridge ticks.
    fn step(&mut self) {
        self.now += STEP_US;
        let dt = STEP_US as f64 * 1e-6;
        let before = self.position;
        if let Some(target) = self.px4.flight_setpoint_enu_m() {
            let d = target - self.position;
            let h = d.x.hypot(d.y);
            let k = if h > 5.0 * dt { 5.0 * dt / h } else { 1.0 };
            self.position += Vector3::new(d.x * k, d.y * k, d.z.clamp(-dt, dt));
        }
        self.velocity = (self.position - before) / dt;
        self.px4.set_pose(SimPose {
            position_enu_m: self.position,
            velocity_enu_mps: self.velocity,
            attitude: UnitQuaternion::identity(),
            height_above_ground_m: self.position.z - HOME.z,
        });
        let telemetry = self.px4.telemetry(self.now);
        self.deliver_to_core(telemetry);
        if self.companion {
            if let Some(task) = self.task {
                self.core.set_task(task, self.now);
            }
            let out = self.core.tick(self.now).into_iter().map(|f| f.raw_bytes().to_vec()).collect();
            self.deliver_to_px4(out);
        }
        if let Some(hold) = &mut self.hold {
            let companion = self.core.battery().state();
            let cfg = AutopilotConfig::default();
            let out = hold
                .step(self.now, companion)
                .messages
                .iter()
                .map(|m| {
                    let h =
                        MavHeader { system_id: u32::from(cfg.system_id), component_id: cfg.component_id, sequence: 0 };
                    codec::encode_bytes(h, m, None)
                })
                .collect();
            self.deliver_to_px4(out);
        }
    }

    /// The supervision tree escalates now: the bridge's actor stops, and the safe state
    /// engages with what the bridge's core last heard of PX4.
    fn escalate(&mut self) {
        self.companion = false;
        let cfg = AutopilotConfig::default();
        let known = self.core.px4_mode().map(|(armed, custom_mode)| HeldMode { armed, custom_mode });
        self.hold = Some(HoldDecision::new((cfg.target_system_id, cfg.target_component_id), known, self.now));
    }

    /// The times of the loiter commands sent to PX4.
    fn loiter_commands(&self) -> Vec<u64> {
        self.log.iter().filter(|(_, from_px4, m)| !from_px4 && is_loiter(m)).map(|(t, _, _)| *t).collect()
    }

    fn run_until(&mut self, seconds: f64, mut done: impl FnMut(&Self) -> bool) -> bool {
        let end = self.now + (seconds * 1e6) as u64;
        while self.now < end {
            self.step();
            if done(self) {
                return true;
            }
        }
        false
    }

    /// The times of the return commands sent to PX4.
    fn rtl_commands(&self) -> Vec<u64> {
        self.log
            .iter()
            .filter(|(_, from_px4, m)| {
                !from_px4
                    && matches!(m, MavMessage::COMMAND_LONG(c) if c.command == MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH)
            })
            .map(|(t, _, _)| *t)
            .collect()
    }

    /// `battery_remaining` of every SYS_STATUS PX4 sent, with its time.
    fn sys_status(&self) -> Vec<(u64, i8)> {
        self.log
            .iter()
            .filter_map(|(t, _, m)| match m {
                MavMessage::SYS_STATUS(s) => Some((*t, s.battery_remaining)),
                _ => None,
            })
            .collect()
    }
}

/// A small pack, so that the threshold comes within a minute of flight: 2000 mAh at 18 A
/// hovering is 1 % every 4 s.
fn small_pack(initial_percent: f64) -> SimBatteryConfig {
    SimBatteryConfig { capacity_mah: 2_000.0, initial_percent, ..Default::default() }
}

#[test]
fn the_companion_returns_once_below_its_threshold_and_px4_flies_home_and_lands() {
    let mut rig = Rig::new(small_pack(32.0), BatteryConfig::default());
    let mut highest_returning = f64::MIN;
    let landed = rig.run_until(240.0, |r| {
        if r.px4.mode() == Px4Mode::Return {
            highest_returning = highest_returning.max(r.position.z);
        }
        r.px4.return_phase() == Some(ReturnPhase::Landed) && !r.px4.armed()
    });
    assert!(landed, "not landed: mode {:?}, {:?}", rig.px4.mode(), rig.core.battery().status());
    // It flew the survey first, and left it by our command, not PX4's failsafe.
    assert_eq!(rig.px4.mode(), Px4Mode::Return);
    let status = rig.core.battery().status();
    assert_eq!((status.state, status.commands_sent, status.by_px4), (ReturnState::Returning, 1, false), "{status:?}");
    let commands = rig.rtl_commands();
    assert_eq!(commands.len(), 1, "{commands:?}");
    // Not before the threshold: every report up to `confirm_s` before the command was at
    // or above 25 %, and all after that below.
    let sent = commands[0];
    let reports = rig.sys_status();
    let confirm_us = 2_000_000;
    let crossed = reports.iter().find(|(_, p)| *p < 25).expect("a report below 25 %").0;
    assert!(sent >= crossed + confirm_us && sent < crossed + confirm_us + 1_100_000, "crossed {crossed}, sent {sent}");
    assert!(reports.iter().filter(|(t, _)| *t < crossed).all(|(_, p)| *p >= 25));
    // It was flying the survey, and after PX4 accepted nothing more was asked of it.
    assert!(rig.core.mission().status().unwrap().reached.is_some());
    let after: Vec<_> = rig
        .log
        .iter()
        .filter(|(t, from_px4, m)| {
            let asks = match m {
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(_) | MavMessage::MISSION_COUNT(_) => true,
                MavMessage::COMMAND_LONG(c) => {
                    matches!(c.command, MavCmd::MAV_CMD_DO_SET_MODE | MavCmd::MAV_CMD_COMPONENT_ARM_DISARM)
                }
                _ => false,
            };
            *t > sent && !from_px4 && asks
        })
        .collect();
    assert!(after.is_empty(), "{after:?}");
    assert_eq!(rig.core.mission().phase(), MissionPhase::Released);
    // Home, on the ground, disarmed, with charge to spare above PX4's critical level.
    let d = rig.position - HOME;
    assert!(d.x.hypot(d.y) <= 2.0 && d.z.abs() < 0.3, "{:?}", rig.position);
    assert!(rig.px4.battery().remaining_percent() > 7, "{}", rig.px4.battery().remaining_percent());
    // It climbed from the survey's 10 m to the return altitude (15 m) on the way.
    assert!(highest_returning >= HOME.z + 14.0, "{highest_returning}");
    // The panel shows the state and the latest charge.
    let panel = rig.core.vehicle_state(rig.now);
    assert_eq!(panel.battery_return.state, ReturnState::Returning);
    assert_eq!(panel.battery.and_then(|b| b.remaining_pct), Some(rig.px4.battery().remaining_percent()));
    assert_eq!(panel.flight_mode.as_deref(), Some("AUTO.RTL"));
}

#[test]
fn sys_status_and_battery_status_agree_come_at_1_hz_and_only_fall() {
    let mut rig = Rig::new(small_pack(60.0), BatteryConfig { return_at_percent: 0.0, ..Default::default() });
    rig.run_until(40.0, |_| false);
    let sys: Vec<_> = rig
        .log
        .iter()
        .filter_map(|(t, _, m)| match m {
            MavMessage::SYS_STATUS(s) => Some((*t, s.clone())),
            _ => None,
        })
        .collect();
    let bat: Vec<_> = rig
        .log
        .iter()
        .filter_map(|(_, _, m)| match m {
            MavMessage::BATTERY_STATUS(b) => Some(b.clone()),
            _ => None,
        })
        .collect();
    assert!((39..=41).contains(&sys.len()) && sys.len() == bat.len(), "{} {}", sys.len(), bat.len());
    for w in sys.windows(2) {
        assert_eq!(w[1].0 - w[0].0, 1_000_000);
        assert!(w[1].1.battery_remaining <= w[0].1.battery_remaining);
        assert!(w[1].1.voltage_battery <= w[0].1.voltage_battery);
    }
    for ((_, s), b) in sys.iter().zip(&bat) {
        assert_eq!(s.battery_remaining, b.battery_remaining);
        let cells: i32 = b.voltages.iter().filter(|v| **v != u16::MAX).map(|v| i32::from(*v)).sum();
        assert!((cells - i32::from(s.voltage_battery)).abs() <= 6, "{cells} vs {}", s.voltage_battery);
        assert_eq!(s.current_battery, b.current_battery);
    }
    // The charge used is the configured draw over the time armed: between two reports a
    // second apart, armed and hovering or flying, 18 A + 0.6 A per m/s.
    let (first, last) = (&bat[0], &bat[bat.len() - 1]);
    assert!(last.current_consumed > first.current_consumed);
    let flying: Vec<_> = bat.iter().filter(|b| b.current_battery >= 1800).collect();
    assert!(!flying.is_empty() && flying.iter().all(|b| b.current_battery <= 1800 + 60 * 6));
    // The bridge saw the latest.
    let panel = rig.core.vehicle_state(rig.now);
    assert_eq!(panel.battery.and_then(|b| b.remaining_pct), Some(last.battery_remaining));
    assert_eq!(panel.battery_return.state, ReturnState::Normal);
}

#[test]
fn with_the_companion_killed_px4s_critical_failsafe_returns_and_lands() {
    // 20 Ah at 8.5 %: critical (7 %) after about 20 s of flight, emergency (5 %) 80 s later.
    // The companion's own threshold is off: this is PX4's failsafe alone.
    let pack = SimBatteryConfig { capacity_mah: 20_000.0, initial_percent: 8.5, ..Default::default() };
    let mut rig = Rig::new(pack, BatteryConfig { return_at_percent: 0.0, ..Default::default() });
    assert!(rig.run_until(60.0, |r| r.core.mission().phase() == MissionPhase::Flying));
    // Killed while the charge is above the critical level: nothing more from it.
    assert!(rig.px4.battery().remaining_percent() > 7);
    rig.companion = false;
    let sent_before = rig.log.iter().filter(|(_, from_px4, _)| !from_px4).count();
    let returned = rig.run_until(120.0, |r| r.px4.mode() == Px4Mode::Return);
    assert!(returned, "no failsafe at {} %", rig.px4.battery().remaining_percent());
    assert_eq!(rig.px4.battery().remaining_percent(), 7);
    let landed = rig.run_until(120.0, |r| !r.px4.armed());
    assert!(landed, "{:?} at {:?}", rig.px4.return_phase(), rig.position);
    assert_eq!((rig.px4.mode(), rig.px4.return_phase()), (Px4Mode::Return, Some(ReturnPhase::Landed)));
    let d = rig.position - HOME;
    assert!(d.x.hypot(d.y) <= 2.0 && d.z.abs() < 0.3, "{:?}", rig.position);
    assert_eq!(rig.log.iter().filter(|(_, from_px4, _)| !from_px4).count(), sent_before);
    assert!(rig.rtl_commands().is_empty());
}

#[test]
fn the_scout_stops_its_setpoints_once_px4_returns_and_never_asks_for_offboard_again() {
    let mut rig = Rig::scout(small_pack(32.0));
    let landed = rig.run_until(240.0, |r| r.px4.return_phase() == Some(ReturnPhase::Landed) && !r.px4.armed());
    assert!(landed, "not landed: mode {:?}, {:?}", rig.px4.mode(), rig.core.battery().status());
    let commands = rig.rtl_commands();
    assert_eq!(commands.len(), 1, "{commands:?}");
    let sent = commands[0];
    // It flew offboard toward its task until then, streaming setpoints…
    let setpoints = |from: u64, to: u64| {
        rig.log
            .iter()
            .filter(|(t, from_px4, m)| {
                !from_px4 && *t >= from && *t < to && matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_))
            })
            .count()
    };
    assert!(setpoints(sent - 5_000_000, sent) >= 45, "{}", setpoints(sent - 5_000_000, sent));
    // …and none after PX4 accepted (in lock-step, at once), nor a mode or arm command.
    assert_eq!(setpoints(sent + 1, u64::MAX), 0);
    let commands_after = rig
        .log
        .iter()
        .filter(|(t, from_px4, m)| {
            *t > sent
                && !from_px4
                && matches!(m, MavMessage::COMMAND_LONG(c)
            if c.command != MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL && c.command != MavCmd::MAV_CMD_REQUEST_MESSAGE)
        })
        .count();
    assert_eq!(commands_after, 0);
    assert_eq!(rig.core.offboard().phase(), OffboardPhase::Released);
    let d = rig.position - HOME;
    assert!(d.x.hypot(d.y) <= 2.0 && d.z.abs() < 0.3, "{:?}", rig.position);
}

#[test]
fn an_escalation_during_the_companions_return_leaves_px4_to_fly_home_and_land() {
    let mut rig = Rig::new(small_pack(32.0), BatteryConfig::default());
    let returning =
        rig.run_until(240.0, |r| r.core.battery().state() == ReturnState::Returning && r.px4.mode() == Px4Mode::Return);
    assert!(returning, "no return: {:?}", rig.core.battery().status());
    // Part of the way home, the tree gives up and the safe state engages.
    rig.run_until(3.0, |_| false);
    assert_ne!(rig.px4.return_phase(), Some(ReturnPhase::Landed), "escalated on the way home");
    let escalated_at = rig.now;
    rig.escalate();
    let landed = rig.run_until(240.0, |r| r.px4.return_phase() == Some(ReturnPhase::Landed) && !r.px4.armed());
    assert!(landed, "not landed: mode {:?} at {:?}", rig.px4.mode(), rig.position);
    assert_eq!(rig.loiter_commands(), Vec::<u64>::new(), "the hold loitered over the return");
    assert_eq!(rig.px4.mode(), Px4Mode::Return);
    let d = rig.position - HOME;
    assert!(d.x.hypot(d.y) <= 2.0 && d.z.abs() < 0.3, "{:?}", rig.position);
    // The hold went on beating once a second, and said nothing else to PX4.
    let held: Vec<_> = rig.log.iter().filter(|(t, from_px4, _)| *t > escalated_at && !from_px4).collect();
    assert!(held.iter().all(|(_, _, m)| matches!(m, MavMessage::HEARTBEAT(_))), "{held:?}");
    let seconds = (rig.now - escalated_at) / 1_000_000;
    assert!(held.len() as u64 >= seconds && held.len() as u64 <= seconds + 2, "{} in {seconds} s", held.len());
    assert_eq!(rig.hold.as_ref().map(HoldDecision::action), Some(HoldAction::LeaveReturn));
}

#[test]
fn an_escalation_before_px4s_battery_failsafe_loiters_then_gives_way_to_its_return() {
    // As with the companion killed: 20 Ah at 8.5 %, critical (7 %) after about 20 s of
    // flight; the companion's own threshold is off.
    let pack = SimBatteryConfig { capacity_mah: 20_000.0, initial_percent: 8.5, ..Default::default() };
    let mut rig = Rig::new(pack, BatteryConfig { return_at_percent: 0.0, ..Default::default() });
    assert!(rig.run_until(60.0, |r| r.core.mission().phase() == MissionPhase::Flying));
    assert!(rig.px4.battery().remaining_percent() > 7);
    rig.escalate();
    // The safe state holds position while the charge lasts…
    assert!(rig.run_until(5.0, |r| r.px4.mode() == Px4Mode::Loiter), "{:?}", rig.px4.mode());
    // …until PX4's own failsafe sends it home; from then on nothing undoes the return.
    let returned = rig.run_until(120.0, |r| r.px4.mode() == Px4Mode::Return);
    assert!(returned, "no failsafe at {} %", rig.px4.battery().remaining_percent());
    let return_at = rig.now;
    let landed = rig.run_until(150.0, |r| !r.px4.armed());
    assert!(landed, "{:?} at {:?}", rig.px4.return_phase(), rig.position);
    assert_eq!((rig.px4.mode(), rig.px4.return_phase()), (Px4Mode::Return, Some(ReturnPhase::Landed)));
    let d = rig.position - HOME;
    assert!(d.x.hypot(d.y) <= 2.0 && d.z.abs() < 0.3, "{:?}", rig.position);
    let loiters = rig.loiter_commands();
    assert!(!loiters.is_empty());
    assert!(loiters.iter().all(|t| *t < return_at), "loitered over the return: {loiters:?} (return at {return_at})");
    assert!(rig.rtl_commands().is_empty());
}

#[test]
fn an_escalation_mid_survey_with_charge_to_spare_holds_position() {
    let mut rig = Rig::new(small_pack(90.0), BatteryConfig::default());
    assert!(rig.run_until(60.0, |r| r.core.mission().phase() == MissionPhase::Flying && r.position.z > HOME.z + 5.0));
    rig.escalate();
    let escalated_at = rig.now;
    assert!(rig.run_until(5.0, |r| r.px4.mode() == Px4Mode::Loiter), "{:?}", rig.px4.mode());
    rig.run_until(2.0, |_| false);
    let here = rig.position;
    rig.run_until(8.0, |_| false);
    assert_eq!(rig.px4.mode(), Px4Mode::Loiter);
    assert!((rig.position - here).norm() < 0.1, "{here:?} → {:?}", rig.position);
    // Once a second (the first at the first step, on the bridge's last heartbeat).
    let loiters = rig.loiter_commands();
    let seconds = (rig.now - escalated_at) / 1_000_000;
    assert!(loiters.len() as u64 >= seconds && loiters.len() as u64 <= seconds + 2, "{loiters:?}");
    assert_eq!(loiters[0], escalated_at + STEP_US);
}
