//! The enable sequence against a scripted PACMOD: ready, not ready, override, fault, stale
//! reports, unknown firmware, supervisory enable.

mod support;

use glide_drive_by_wire::codec::{self, FirmwareVersion, Message};
use glide_drive_by_wire::core::{Alarm, EngageRefusal, HoldReason, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::SimPacmodScript;
use support::{any_enabled, cmd, pedal, Rig};

#[test]
fn ready_pacmod_engages_only_after_an_explicit_request() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.steps(10, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Standby);
    assert!(!rig.sim.actuators().enabled, "no engage request, yet enabled");
    assert!(!rig.sent.iter().any(|(_, f)| any_enabled(std::slice::from_ref(f))));
    rig.step(Some(cmd(1.0, 0.0)), Some(OperatorRequest::Engage));
    rig.steps(3, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert!(rig.sim.actuators().enabled);
    assert!(rig.core.status().pacmod_enabled);
}

#[test]
fn not_ready_is_refused_after_the_timeout_and_never_enables() {
    let mut rig = Rig::new(SimPacmodScript { ready: false, ..Default::default() });
    rig.steps(3, None);
    rig.step(None, Some(OperatorRequest::Engage));
    assert_eq!(rig.core.mode(), Mode::Engaging);
    rig.steps(40, None);
    assert_eq!(rig.core.mode(), Mode::Standby);
    assert_eq!(rig.core.status().last_refusal, Some(EngageRefusal::NotReady));
    assert!(!rig.sent.iter().any(|(_, f)| any_enabled(std::slice::from_ref(f))), "ENABLE raised while not ready");
}

#[test]
fn unknown_firmware_is_refused_and_nothing_is_sent() {
    let script = SimPacmodScript {
        firmware: FirmwareVersion { major: 3, minor: 4, patch: 0, build: *b"0000" },
        ..Default::default()
    };
    let mut rig = Rig::new(script);
    rig.steps(3, None);
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(5, None);
    assert_eq!(rig.core.mode(), Mode::FirmwareRejected);
    let st = rig.core.status();
    assert_eq!(st.last_refusal, Some(EngageRefusal::UnknownFirmware));
    assert!(st.alarms.contains(&Alarm::UnknownFirmware));
    assert!(rig.sent.is_empty(), "frames sent to unknown firmware: {:?}", rig.sent.first());
}

#[test]
fn no_firmware_report_means_no_enable() {
    let mut rig = Rig::new(SimPacmodScript { silent: true, ..Default::default() });
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(5, None);
    assert_eq!(rig.core.mode(), Mode::AwaitingFirmware);
    assert_eq!(rig.core.status().last_refusal, Some(EngageRefusal::FirmwareNotReported));
    assert!(rig.sent.is_empty());
}

#[test]
fn active_fault_refuses_engage() {
    let mut rig = Rig::new(SimPacmodScript { fault: true, ..Default::default() });
    rig.steps(3, None);
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(40, None);
    assert_eq!(rig.core.status().last_refusal, Some(EngageRefusal::Fault));
    assert!(rig.core.status().alarms.contains(&Alarm::ReportedFault));
    assert!(!rig.sim.actuators().enabled);
}

#[test]
fn stale_reports_refuse_engage() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.steps(3, None);
    rig.sim.script.silent = true;
    rig.steps(35, None); // > 1 s without reports
    assert!(rig.core.status().alarms.contains(&Alarm::StaleReports));
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(40, None);
    assert_eq!(rig.core.status().last_refusal, Some(EngageRefusal::StaleReports));
}

#[test]
fn latched_override_is_cleared_by_engaging_once_the_human_lets_go() {
    let mut rig = Rig::new(SimPacmodScript { human_override: true, ..Default::default() });
    rig.steps(3, None);
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(40, None);
    assert_eq!(rig.core.status().last_refusal, Some(EngageRefusal::OverrideActive));
    // The human lets go; the override stays latched until an engage clears it.
    rig.sim.script.human_override = false;
    rig.steps(3, None);
    rig.step(None, Some(OperatorRequest::Engage));
    rig.steps(5, None);
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert!(rig.sim.actuators().enabled);
}

#[test]
fn human_override_disables_and_stays_disabled_until_re_engaged() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Engaged);
    rig.sim.script.human_override = true;
    rig.steps(3, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Overridden);
    rig.sim.script.human_override = false;
    rig.sent.clear();
    rig.steps(30, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Overridden, "re-enabled without an engage request");
    assert!(rig.core.status().alarms.contains(&Alarm::HumanOverride));
    assert!(!rig.sent.iter().any(|(_, f)| any_enabled(std::slice::from_ref(f))));
    rig.step(Some(cmd(1.0, 0.0)), Some(OperatorRequest::Engage));
    rig.steps(5, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Engaged);
}

#[test]
fn fault_while_engaged_brakes_and_stays_enabled() {
    let mut rig = Rig::new(SimPacmodScript { speed_mps: Some(1.0), ..Default::default() });
    rig.sim.script.speed_mps = Some(0.0);
    rig.engage(Some(cmd(1.0, 0.0)));
    rig.sim.script.speed_mps = Some(1.0);
    rig.sim.script.fault = true;
    let out = rig.step(Some(cmd(1.0, 0.0)), None);
    let out2 = rig.step(Some(cmd(1.0, 0.0)), None);
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert_eq!(rig.core.status().hold, Some(HoldReason::Fault));
    for frames in [out, out2] {
        assert_eq!(pedal(&frames, true), Some((true, 0.7)));
        assert_eq!(pedal(&frames, false), Some((true, 0.0)));
    }
}

#[test]
fn stale_reports_while_engaged_keep_braking_enabled_and_raise_an_alarm() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.0)));
    rig.sim.script.silent = true;
    let mut last = Vec::new();
    for _ in 0..40 {
        last = rig.step(Some(cmd(1.0, 0.0)), None);
    }
    let st = rig.core.status();
    assert_eq!(st.mode, Mode::Engaged);
    assert!(st.alarms.contains(&Alarm::StaleReports));
    assert_eq!(st.hold, Some(HoldReason::Fault));
    assert_eq!(pedal(&last, true), Some((true, 0.7)));
}

#[test]
fn estop_commands_no_motion() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(2.0, 0.0)));
    rig.sim.script.estop = true;
    rig.step(Some(cmd(2.0, 0.0)), None);
    let out = rig.step(Some(cmd(2.0, 0.0)), None);
    assert_eq!(rig.core.status().hold, Some(HoldReason::Estop));
    assert_eq!(pedal(&out, false).map(|p| p.1), Some(0.0));
    assert!(pedal(&out, true).is_some_and(|p| p.1 >= 0.7));
}

#[test]
fn supervisory_enable_goes_out_with_a_valid_counter_before_enable() {
    let mut rig = Rig::new(SimPacmodScript { supervisory_enable_required: true, ..Default::default() });
    rig.engage(Some(cmd(0.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert!(rig.sim.actuators().enabled, "PACMOD did not accept the supervisory enable");
    let first_enable = rig.sent.iter().position(|(_, f)| any_enabled(std::slice::from_ref(f))).expect("enabled");
    let sup: Vec<(usize, u8)> = rig
        .sent
        .iter()
        .enumerate()
        .filter_map(|(i, (_, f))| match codec::decode(f) {
            Ok(Message::SupervisoryCtrl(s, ok)) if s.enable => {
                assert!(ok, "bad complement");
                Some((i, s.counter))
            }
            _ => None,
        })
        .collect();
    assert!(sup.first().is_some_and(|(i, _)| *i < first_enable));
    for w in sup.windows(2) {
        assert_eq!(w[1].1, (w[0].1 + 1) & 0x0F, "counter must advance by one");
    }
}

#[test]
fn safe_state_holds_the_brake_and_refuses_engage() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.0)));
    rig.safe_state = true;
    let out = rig.step(Some(cmd(1.0, 0.0)), None);
    assert_eq!(rig.core.status().hold, Some(HoldReason::SafeState));
    assert_eq!(pedal(&out, true), Some((true, 0.7)));
    rig.steps(60, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert_eq!(rig.sim.actuators().brake, 0.7);
}

#[test]
fn a_restarted_core_keeps_braking_an_enabled_pacmod_until_engaged_again() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.1)));
    rig.steps(10, Some(cmd(1.0, 0.1)));
    assert!(rig.sim.actuators().accel > 0.0);
    let firmware = rig.core.firmware().expect("firmware known");
    // The actor died and restarted at once: a resumed core takes over.
    rig.core = glide_drive_by_wire::core::DriveByWire::resume(
        glide_drive_by_wire::DriveByWireConfig::default(),
        glide_params::UgvParams::default(),
        firmware,
    );
    rig.step(Some(cmd(1.0, 0.1)), None); // no reports seen yet by this core
    let out = rig.step(Some(cmd(1.0, 0.1)), None);
    assert_eq!(rig.core.mode(), Mode::Engaged);
    assert_eq!(rig.core.status().hold, Some(HoldReason::AwaitingEngage));
    assert_eq!(pedal(&out, true), Some((true, 0.7)));
    rig.steps(10, Some(cmd(1.0, 0.1)));
    let a = rig.sim.actuators();
    assert!(a.enabled && a.brake == 0.7 && a.accel == 0.0, "{a:?}");
    rig.step(Some(cmd(1.0, 0.1)), Some(OperatorRequest::Engage));
    rig.steps(5, Some(cmd(1.0, 0.1)));
    assert_eq!(rig.core.status().hold, None);
    assert!(rig.sim.actuators().accel > 0.0);
}

#[test]
fn a_restarted_core_starts_over_when_pacmod_is_no_longer_enabled() {
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.steps(3, None);
    let firmware = rig.core.firmware().expect("firmware known");
    rig.core = glide_drive_by_wire::core::DriveByWire::resume(
        glide_drive_by_wire::DriveByWireConfig::default(),
        glide_params::UgvParams::default(),
        firmware,
    );
    rig.steps(3, Some(cmd(1.0, 0.0)));
    assert_eq!(rig.core.mode(), Mode::Standby);
    assert!(!rig.sim.actuators().enabled);
}

#[test]
fn brake_hold_takes_over_an_enabled_pacmod_and_brakes() {
    use glide_drive_by_wire::safe_state::BrakeHold;
    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.0)));
    rig.steps(10, Some(cmd(1.0, 0.0)));
    assert!(rig.sim.actuators().accel > 0.0);
    let firmware = rig.core.firmware().expect("firmware");
    let core = glide_drive_by_wire::core::DriveByWire::resume(
        glide_drive_by_wire::DriveByWireConfig::default(),
        glide_params::UgvParams::default(),
        firmware,
    );
    // The tree stopped; the safe-state hook holds on its own thread with the same PACMOD.
    let mut hold = BrakeHold::new(rig.sim.clone(), core);
    let mut now = rig.now_us;
    for _ in 0..30 {
        now += support::PERIOD_US;
        assert!(hold.period(now) > 0, "the hold sent nothing");
    }
    let a = hold.bus_mut().actuators();
    assert!(a.enabled && a.brake == 0.7 && a.accel == 0.0, "{a:?}");
    assert_eq!(hold.core().status().hold, Some(HoldReason::SafeState));
}

#[test]
fn an_observed_brake_hold_shows_the_observer_every_frame_it_sends_and_receives() {
    use glide_drive_by_wire::bus::{Direction, FrameObserver};
    use glide_drive_by_wire::codec::{self, Message, PacmodFrame, Pedal};
    use glide_drive_by_wire::safe_state::{BrakeHold, ObservedBus};
    use std::sync::{Arc, Mutex};

    let mut rig = Rig::new(SimPacmodScript::default());
    rig.engage(Some(cmd(1.0, 0.0)));
    rig.steps(10, Some(cmd(1.0, 0.0)));
    let core = glide_drive_by_wire::core::DriveByWire::resume(
        glide_drive_by_wire::DriveByWireConfig::default(),
        glide_params::UgvParams::default(),
        rig.core.firmware().expect("firmware"),
    );
    let seen: Arc<Mutex<Vec<(Direction, PacmodFrame)>>> = Arc::default();
    let log = seen.clone();
    let observer: FrameObserver<PacmodFrame> = Arc::new(move |d, f| log.lock().unwrap().push((d, *f)));
    let mut hold = BrakeHold::new(ObservedBus::new(rig.sim.clone(), observer), core);
    let (mut now, mut sent) = (rig.now_us, 0);
    for _ in 0..30 {
        now += support::PERIOD_US;
        sent += hold.period(now);
    }
    let seen = seen.lock().unwrap();
    let of = |d: Direction| seen.iter().filter(move |(w, _)| *w == d).map(|(_, f)| f);
    assert_eq!(of(Direction::Sent).count(), sent, "every frame sent was shown");
    assert!(of(Direction::Received).count() > 0, "PACMOD's reports were shown");
    let braking = of(Direction::Sent)
        .any(|f| matches!(codec::decode(f), Ok(Message::PedalCmd(c)) if c.pedal == Pedal::Brake && c.ratio == 0.7));
    assert!(braking, "the hold's brake command was shown");
}
