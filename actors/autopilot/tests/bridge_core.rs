//! The bridge's core on hand-made frames: which flight controller it locks onto, telemetry
//! from one that never answers TIMESYNC, and the failsafe parameters asked for until
//! answered.

use glide_autopilot::codec::encode_bytes;
use glide_autopilot::config::AutopilotConfig;
use glide_autopilot::mavlink_common::{
    MavAutopilot, MavMessage, MavModeFlag, MavParamType, MavState, MavType, ATTITUDE_QUATERNION_DATA, HEARTBEAT_DATA,
    PARAM_VALUE_DATA,
};
use glide_autopilot::{AutopilotCore, ClockMode, SystemLock};
use glide_params::Datum;
use mavlink::MavHeader;

const S: u64 = 1_000_000;

fn heartbeat(mavtype: MavType, autopilot: MavAutopilot) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype,
        autopilot,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn from(core: &mut AutopilotCore, system: u8, component: u8, msg: &MavMessage, now_us: u64) {
    let header = MavHeader { system_id: u32::from(system), component_id: component, sequence: 0 };
    let _ = core.handle_bytes(&encode_bytes(header, msg, None), now_us);
}

fn px4() -> MavMessage {
    heartbeat(MavType::MAV_TYPE_QUADROTOR, MavAutopilot::MAV_AUTOPILOT_PX4)
}

fn gcs() -> MavMessage {
    heartbeat(MavType::MAV_TYPE_GCS, MavAutopilot::MAV_AUTOPILOT_INVALID)
}

#[test]
fn a_configured_system_is_the_only_one_adopted() {
    let cfg = AutopilotConfig { target_system_id: 1, ..AutopilotConfig::default() };
    let mut core = AutopilotCore::new(cfg, &Datum::default(), None);
    // A ground station and another vehicle's PX4 are heard first.
    from(&mut core, 255, 190, &gcs(), 0);
    from(&mut core, 7, 1, &px4(), 10);
    assert!(!core.link_state(20).connected);
    from(&mut core, 1, 1, &px4(), 30);
    from(&mut core, 7, 1, &px4(), 40);
    let link = core.link_state(50);
    assert!(link.connected, "{link:?}");
    assert_eq!((link.system_id, link.lock), (Some(1), Some(SystemLock::Configured)));
    assert_eq!(link.frames_dropped.other_system, 3, "the GCS and both of the other PX4's heartbeats");
    assert!(link.summary().contains("system 1 (configured)"), "{}", link.summary());
}

#[test]
fn with_any_system_allowed_only_an_autopilot_component_is_adopted() {
    let cfg = AutopilotConfig { target_system_id: 0, allow_any_system: true, ..AutopilotConfig::default() };
    let mut core = AutopilotCore::new(cfg, &Datum::default(), None);
    from(&mut core, 255, 190, &gcs(), 0);
    // A PX4-flavoured heartbeat from a camera component, and one from a GCS typed vehicle.
    from(&mut core, 4, 100, &px4(), 10);
    from(&mut core, 5, 1, &heartbeat(MavType::MAV_TYPE_GCS, MavAutopilot::MAV_AUTOPILOT_PX4), 20);
    assert_eq!(core.link_state(30).system_id, None);
    from(&mut core, 9, 1, &px4(), 40);
    let link = core.link_state(50);
    assert_eq!((link.system_id, link.lock), (Some(9), Some(SystemLock::FirstAutopilotHeard)));
    from(&mut core, 1, 1, &px4(), 60);
    assert_eq!(core.link_state(70).system_id, Some(9), "locked: later autopilots are counted, not adopted");
}

#[test]
fn the_shipped_default_refuses_any_system_without_the_switch() {
    use glide_params::{Validate, Validator};
    let mut v = Validator::new();
    AutopilotConfig { target_system_id: 0, ..AutopilotConfig::default() }.validate(&mut v);
    let problems = v.into_problems();
    assert!(
        problems.iter().any(|(k, why)| k == "target_system_id" && why.contains("allow_any_system")),
        "{problems:?}"
    );
}

#[test]
fn telemetry_without_timesync_is_held_back_then_stamped_when_received() {
    let cfg = AutopilotConfig { unsynced_wait_s: 1.0, receive_time_error_s: 0.08, ..AutopilotConfig::default() };
    let mut core = AutopilotCore::new(cfg, &Datum::default(), None);
    from(&mut core, 1, 1, &px4(), 0);
    let attitude = |boot_ms| {
        MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
            time_boot_ms: boot_ms,
            q1: 1.0,
            ..Default::default()
        })
    };
    // 20 Hz for 2 s; PX4 never answers TIMESYNC.
    for k in 0..40u64 {
        let now = 100_000 + k * 50_000;
        from(&mut core, 1, 1, &attitude(5_000 + k as u32 * 50), now);
        if now < 100_000 + S {
            assert_eq!(core.clock_mode(), ClockMode::Waiting, "at {now}");
        }
    }
    let link = core.link_state(2 * S);
    assert_eq!(link.clock, ClockMode::ReceiveTime);
    assert_eq!(link.samples_before_sync, 20, "the first second held back");
    assert_eq!(link.stamp_error_s, Some(0.08));
    let (newest_attitude, _) = core.telemetry().latest_stamps();
    assert_eq!(newest_attitude, Some(100_000 + 39 * 50_000), "stamped at its receive time");
    assert!(link.summary().contains("NO TIMESYNC"), "{}", link.summary());
}

#[test]
fn failsafe_parameters_are_asked_for_until_answered_less_and_less_often() {
    let mut core = AutopilotCore::new(AutopilotConfig::default(), &Datum::default(), None);
    let requests = |core: &mut AutopilotCore, now: u64| {
        core.tick(now)
            .iter()
            .filter(|f| f.message_id() == 20) // PARAM_REQUEST_READ
            .count()
    };
    let mut rounds = Vec::new();
    for k in 0..=600u64 {
        let now = k * 100_000;
        if k % 10 == 0 {
            from(&mut core, 1, 1, &px4(), now);
        }
        if requests(&mut core, now) > 0 {
            rounds.push(now / 100_000);
        }
    }
    // At 0, 1, 3, 7, 15, 31 s, then every 30 s.
    assert_eq!(rounds, vec![0, 10, 30, 70, 150, 310], "tenths of a second");
    let value = |name: &str, v: f32, kind| {
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: v,
            param_count: 2,
            param_index: 0,
            param_id: name.into(),
            param_type: kind,
        })
    };
    from(&mut core, 1, 1, &value("COM_OF_LOSS_T", 1.0, MavParamType::MAV_PARAM_TYPE_REAL32), 61 * S);
    from(&mut core, 1, 1, &value("COM_OBL_RC_ACT", 0.0, MavParamType::MAV_PARAM_TYPE_INT32), 61 * S);
    let later: usize = (0..100u64).map(|k| requests(&mut core, 62 * S + k * S)).sum();
    assert_eq!(later, 0, "answered: no more requests");
    assert!(core.failsafe_params()[0].is_some() && core.failsafe_params()[1].is_some());
}
