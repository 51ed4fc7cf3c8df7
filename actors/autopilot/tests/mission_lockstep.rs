//! The mission protocol between the bridge's core and the simulated PX4, in lock-step:
//! every frame is delivered (or, to test recovery, lost) in simulated time, and a simple
//! airframe flies where the simulated PX4 flies.

use std::collections::VecDeque;

use glide_autopilot::codec;
use glide_autopilot::geodesy::FleetDatum;
use glide_autopilot::mavlink_common::{MavMessage, MavMissionResult};
use glide_autopilot::mission::build::survey;
use glide_autopilot::mission::{Mission, MissionConfig, MissionPhase};
use glide_autopilot::sim::{Px4Mode, SimPose, SimPx4, SimPx4Config};
use glide_autopilot::{AutopilotConfig, AutopilotCore};
use glide_messages::{Area, Point2};
use glide_params::Datum;
use nalgebra::{UnitQuaternion, Vector3};

const STEP_US: u64 = 50_000;
const T0: u64 = 1_000_000_000;

/// Which way a frame goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum To {
    Bridge,
    Px4,
}

fn decode(bytes: &[u8]) -> Vec<MavMessage> {
    codec::split_frames(bytes).iter().filter_map(|r| codec::accept(r, None).ok()).map(|(_, m)| m).collect()
}

/// Decides which frames are lost.
type Loss = Box<dyn FnMut(To, &MavMessage) -> bool>;

struct Rig {
    core: AutopilotCore,
    px4: SimPx4,
    now: u64,
    position: Vector3<f64>,
    /// Every mission message sent, in order, with its direction.
    sent: Vec<(To, MavMessage)>,
    lose: Loss,
}

/// The survey over a 40 × 30 m field at 10 m: 20 m footprint (90°), 16 m spacing, 2 m
/// inside the fence: a take-off and two transects.
fn field_mission() -> Mission {
    let field = Area::rectangle(Point2::new(0.0, 0.0), Point2::new(40.0, 30.0)).unwrap();
    let cfg = MissionConfig { enabled: true, altitude_m: 10.0, ..Default::default() };
    survey(&field, &cfg, 90f64.to_radians(), &FleetDatum::new(&Datum::default())).unwrap()
}

impl Rig {
    fn new(mission: Mission, px4: SimPx4Config) -> Self {
        let cfg = AutopilotConfig {
            mission: MissionConfig { enabled: true, auto_arm: true, ..Default::default() },
            ..Default::default()
        };
        let mut core = AutopilotCore::new(cfg, &Datum::default(), None);
        core.set_mission(mission);
        let position = px4.local_origin_enu_m;
        Self { core, px4: SimPx4::new(px4, None), now: T0, position, sent: Vec::new(), lose: Box::new(|_, _| false) }
    }

    fn deliver(&mut self, queue: &mut VecDeque<(To, Vec<u8>)>) {
        while let Some((to, bytes)) = queue.pop_front() {
            let msgs = decode(&bytes);
            for m in &msgs {
                if matches!(
                    m,
                    MavMessage::MISSION_COUNT(_)
                        | MavMessage::MISSION_ITEM_INT(_)
                        | MavMessage::MISSION_REQUEST_INT(_)
                        | MavMessage::MISSION_ACK(_)
                ) {
                    self.sent.push((to, m.clone()));
                }
            }
            if msgs.iter().any(|m| (self.lose)(to, m)) {
                continue;
            }
            match to {
                To::Bridge => queue.extend(self.core.handle_bytes(&bytes, self.now).into_iter().map(|b| (To::Px4, b))),
                To::Px4 => queue.extend(self.px4.receive(&bytes, self.now).into_iter().map(|b| (To::Bridge, b))),
            }
        }
    }

    /// One step: the airframe flies toward PX4's target (5 m/s, 1 m/s vertically), PX4
    /// sends its telemetry, the bridge ticks.
    fn step(&mut self) {
        self.now += STEP_US;
        let dt = STEP_US as f64 * 1e-6;
        if let Some(target) = self.px4.flight_setpoint_enu_m() {
            let d = target - self.position;
            let h = d.x.hypot(d.y);
            let k = if h > 5.0 * dt { 5.0 * dt / h } else { 1.0 };
            self.position += Vector3::new(d.x * k, d.y * k, d.z.clamp(-dt, dt));
        }
        self.px4.set_pose(SimPose {
            position_enu_m: self.position,
            velocity_enu_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            height_above_ground_m: self.position.z,
        });
        let mut queue: VecDeque<_> = self.px4.telemetry(self.now).into_iter().map(|b| (To::Bridge, b)).collect();
        self.deliver(&mut queue);
        let mut queue: VecDeque<_> =
            self.core.tick(self.now).into_iter().map(|f| (To::Px4, f.raw_bytes().to_vec())).collect();
        self.deliver(&mut queue);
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

    fn phase(&self) -> MissionPhase {
        self.core.mission().phase()
    }

    fn items_sent(&self, seq: u16) -> usize {
        self.sent
            .iter()
            .filter(|(to, m)| *to == To::Px4 && matches!(m, MavMessage::MISSION_ITEM_INT(i) if i.seq == seq))
            .count()
    }

    /// PX4 holds exactly the mission the bridge was given.
    fn assert_px4_has(&self, mission: &Mission) {
        let got = self.px4.mission_items();
        assert_eq!(got.len(), mission.items().len());
        for (seq, (g, want)) in got.iter().zip(mission.items()).enumerate() {
            assert_eq!(usize::from(g.seq), seq);
            assert_eq!(
                (g.command, g.frame, g.x, g.y, g.z),
                (want.command, want.frame, want.x, want.y, want.z),
                "{seq}"
            );
        }
    }
}

#[test]
fn the_survey_is_uploaded_started_and_flown_with_its_progress_in_the_status() {
    let mission = field_mission();
    assert_eq!(mission.count(), 5);
    let mut rig = Rig::new(mission.clone(), SimPx4Config::default());
    let mut currents = Vec::new();
    let flown = rig.run_until(120.0, |r| {
        currents.extend(r.core.vehicle_state(r.now).mission.and_then(|m| m.current));
        r.phase() == MissionPhase::Complete
    });
    assert!(flown, "not flown in 120 s: {:?}", rig.core.mission().status());
    rig.assert_px4_has(&mission);
    assert_eq!((rig.px4.mode(), rig.px4.armed(), rig.px4.missions_accepted()), (Px4Mode::Mission, true, 1));
    let status = rig.core.vehicle_state(rig.now).mission.unwrap();
    assert_eq!((status.items, status.uploaded, status.resends, status.reached), (5, 5, 0, Some(4)), "{status:?}");
    assert_eq!(rig.core.vehicle_state(rig.now).flight_mode.as_deref(), Some("AUTO.MISSION"));
    // Every item was current in turn, in order.
    currents.dedup();
    assert_eq!(currents, [0, 1, 2, 3, 4]);
    // The airframe ends on the last waypoint, 10 m up.
    let last = mission.items()[4];
    let d = FleetDatum::new(&Datum::default()).to_enu(f64::from(last.x) * 1e-7, f64::from(last.y) * 1e-7, 0.0);
    assert!((rig.position - Vector3::new(d.x, d.y, 10.0)).norm() < 2.5, "{:?} vs {d:?}", rig.position);
}

#[test]
fn a_lost_request_a_lost_item_and_a_lost_ack_are_recovered_by_resending() {
    let mission = field_mission();
    let mut rig = Rig::new(mission.clone(), SimPx4Config::default());
    let mut lost = [false; 3];
    rig.lose = Box::new(move |to, m| match (to, m) {
        (To::Bridge, MavMessage::MISSION_REQUEST_INT(r)) if r.seq == 2 && !lost[0] => {
            lost[0] = true;
            true
        }
        (To::Px4, MavMessage::MISSION_ITEM_INT(i)) if i.seq == 3 && !lost[1] => {
            lost[1] = true;
            true
        }
        (To::Bridge, MavMessage::MISSION_ACK(_)) if !lost[2] => {
            lost[2] = true;
            true
        }
        _ => false,
    });
    assert!(rig.run_until(30.0, |r| r.phase() != MissionPhase::Uploading && r.phase() != MissionPhase::Waiting));
    assert_eq!(rig.phase(), MissionPhase::SettingMode, "{:?}", rig.core.mission().status());
    rig.assert_px4_has(&mission);
    // Request 2 lost: item 1 went again and PX4 asked again; item 3 lost: it went again;
    // the acknowledgement lost: the last item went again and PX4 acknowledged it again.
    assert_eq!((rig.items_sent(1), rig.items_sent(2), rig.items_sent(3), rig.items_sent(4)), (2, 1, 2, 2));
    assert_eq!(rig.core.mission().status().unwrap().resends, 3);
    assert!(rig.run_until(120.0, |r| r.phase() == MissionPhase::Complete));
}

#[test]
fn a_refused_upload_is_a_failure_with_its_reason_and_nothing_is_flown() {
    let mut rig = Rig::new(field_mission(), SimPx4Config { mission_capacity: 3, ..Default::default() });
    assert!(rig.run_until(10.0, |r| r.phase() == MissionPhase::Failed));
    let status = rig.core.mission().status().unwrap();
    let why = status.failure.unwrap();
    assert!(why.contains("refused") && why.contains("MAV_MISSION_NO_SPACE"), "{why}");
    let acks: Vec<_> = rig
        .sent
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
        .collect();
    assert_eq!(acks, [MavMissionResult::MAV_MISSION_NO_SPACE]);
    rig.run_until(5.0, |_| false);
    assert_eq!((rig.px4.mode(), rig.px4.armed()), (Px4Mode::Position, false), "no mode or arm command after a failure");
    assert_eq!(rig.core.vehicle_state(rig.now).mission.unwrap().state, MissionPhase::Failed);
}

#[test]
fn an_autopilot_that_never_answers_fails_the_upload_after_the_retries() {
    let mut rig = Rig::new(field_mission(), SimPx4Config::default());
    rig.lose = Box::new(|to, m| {
        to == To::Bridge && matches!(m, MavMessage::MISSION_REQUEST_INT(_) | MavMessage::MISSION_ACK(_))
    });
    assert!(rig.run_until(30.0, |r| r.phase() == MissionPhase::Failed));
    let counts = rig.sent.iter().filter(|(_, m)| matches!(m, MavMessage::MISSION_COUNT(_))).count();
    assert_eq!(counts, 1 + MissionConfig::default().max_retries as usize);
    let why = rig.core.mission().status().unwrap().failure.unwrap();
    assert!(why.contains("MISSION_COUNT after 6 attempts"), "{why}");
}

impl Rig {
    /// The companion restarts as a new process part-way: a fresh core with `mission`, the
    /// same PX4 flying on; the record of what was sent starts again.
    fn restart_companion(&mut self, mission: Mission) {
        let cfg = AutopilotConfig {
            mission: MissionConfig { enabled: true, auto_arm: true, ..Default::default() },
            ..Default::default()
        };
        self.core = AutopilotCore::new(cfg, &Datum::default(), None);
        self.core.set_mission(mission);
        self.sent.clear();
    }

    /// Mission messages the bridge sent that change PX4's mission.
    fn uploads_sent(&self) -> usize {
        self.sent
            .iter()
            .filter(|(to, m)| {
                *to == To::Px4 && matches!(m, MavMessage::MISSION_COUNT(_) | MavMessage::MISSION_ITEM_INT(_))
            })
            .count()
    }
}

#[test]
fn a_restarted_companion_finds_px4_flying_its_survey_and_leaves_it_flying() {
    let mission = field_mission();
    let mut rig = Rig::new(mission.clone(), SimPx4Config::default());
    assert!(rig.run_until(120.0, |r| r.phase() == MissionPhase::Flying && r.px4.mission_current() >= 2));
    let current = rig.px4.mission_current();
    rig.restart_companion(mission.clone());
    let mut lowest = current;
    assert!(rig.run_until(10.0, |r| {
        lowest = lowest.min(r.px4.mission_current());
        r.phase() != MissionPhase::Waiting && r.phase() != MissionPhase::Checking
    }));
    assert_eq!(rig.phase(), MissionPhase::Flying, "{:?}", rig.core.mission().status());
    let status = rig.core.mission().status().unwrap();
    assert!(status.adopted, "{status:?}");
    assert_eq!(status.found.as_deref(), Some("our mission"));
    // Read back item for item, nothing uploaded: PX4 flies on from where it was.
    assert_eq!((rig.px4.missions_read_back(), rig.px4.missions_accepted()), (1, 1));
    assert!(rig.run_until(120.0, |r| {
        lowest = lowest.min(r.px4.mission_current());
        r.phase() == MissionPhase::Complete
    }));
    assert_eq!(rig.uploads_sent(), 0);
    assert_eq!(lowest, current, "the survey was restarted");
    assert_eq!((rig.px4.mode(), rig.px4.missions_accepted()), (Px4Mode::Mission, 1));
}

#[test]
fn a_restarted_companion_with_another_survey_leaves_px4s_mission_alone() {
    let mut rig = Rig::new(field_mission(), SimPx4Config::default());
    assert!(rig.run_until(120.0, |r| r.phase() == MissionPhase::Flying && r.px4.mission_current() >= 1));
    let current = rig.px4.mission_current();
    // The new process was given another survey (a changed field, say).
    let field = Area::rectangle(Point2::new(0.0, 0.0), Point2::new(60.0, 30.0)).unwrap();
    let cfg = MissionConfig { enabled: true, altitude_m: 10.0, ..Default::default() };
    let other = survey(&field, &cfg, 90f64.to_radians(), &FleetDatum::new(&Datum::default())).unwrap();
    rig.restart_companion(other);
    assert!(rig.run_until(10.0, |r| r.phase() == MissionPhase::Released), "{:?}", rig.core.mission().status());
    let found = rig.core.mission().status().unwrap().found.unwrap();
    assert!(found.starts_with("another mission"), "{found}");
    rig.run_until(5.0, |_| false);
    assert_eq!(rig.uploads_sent(), 0);
    assert_eq!(rig.px4.missions_accepted(), 1);
    assert!(rig.px4.mission_current() >= current);
    assert_eq!((rig.px4.mode(), rig.px4.armed()), (Px4Mode::Mission, true));
}
