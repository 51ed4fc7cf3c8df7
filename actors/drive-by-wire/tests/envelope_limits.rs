//! Property: whatever the command sequence (NaN and infinity included) and whatever PACMOD
//! reports, no frame the core emits exceeds a limit.

mod support;

use glide_drive_by_wire::codec::{self, Gear, Message, Pedal};
use glide_drive_by_wire::core::OperatorRequest;
use glide_drive_by_wire::sim_pacmod::SimPacmodScript;
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use proptest::prelude::*;
use support::{Rig, PERIOD_US};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -5.0f64..5.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e12),
        1 => Just(-1e12),
    ]
}

#[derive(Debug, Clone)]
struct Step {
    command: Option<ControlCommand>,
    speed_mps: f64,
    estop: bool,
    safe_state: bool,
    reengage: bool,
}

fn step() -> impl Strategy<Value = Step> {
    let command = prop_oneof![
        1 => Just(None),
        6 => (any_f64(), any_f64(), any_f64()).prop_map(|(s, w, b)| Some(ControlCommand {
            stamp_us: 0,
            target_speed_mps: s,
            road_wheel_angle_rad: w,
            brake: b,
        })),
    ];
    let speed = prop_oneof![3 => Just(0.0), 6 => -1.5f64..3.0];
    (command, speed, prop::bool::weighted(0.03), prop::bool::weighted(0.03), prop::bool::weighted(0.02)).prop_map(
        |(command, speed_mps, estop, safe_state, reengage)| Step { command, speed_mps, estop, safe_state, reengage },
    )
}

/// Steering frames carry 1 mrad steps; allow one quantum of slack per difference.
const Q: f64 = 0.001;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn no_emitted_frame_exceeds_a_limit(steps in prop::collection::vec(step(), 1..300)) {
        let cfg = DriveByWireConfig::default();
        let ugv = UgvParams::default();
        let ratio = ugv.steering_ratio;
        let max_pos = ugv.max_road_wheel_angle_deg.to_radians() * ratio;
        let max_rate = ugv.max_steering_rate_dps.to_radians() * ratio;
        let max_accel = ugv.max_steering_accel_dps2.to_radians() * ratio;
        let dt = PERIOD_US as f64 * 1e-6;

        let mut rig = Rig::new(SimPacmodScript::default());
        rig.steps(3, None);
        rig.step(None, Some(OperatorRequest::Engage));
        rig.steps(2, None);

        let mut prev_steer: Option<(f64, Option<f64>)> = None; // (position, rate) of the last enabled period
        let mut prev_brake = rig.core.status().brake;
        let deadman_steps = (cfg.deadman_ms * 1000 / PERIOD_US) as usize;
        let mut last_valid: Option<usize> = None; // step of the last finite command, unless a bad one followed
        for (k, s) in steps.iter().enumerate() {
            match s.command {
                Some(c) if c.is_finite() => last_valid = Some(k),
                Some(_) => last_valid = None,
                None => {}
            }
            rig.sim.script.speed_mps = Some(s.speed_mps);
            rig.sim.script.estop = s.estop;
            rig.safe_state = s.safe_state;
            let request = s.reengage.then_some(OperatorRequest::Engage);
            let engaged_gear = rig.sim.actuators().gear;
            let frames = rig.step(s.command, request);
            let (mut accel, mut brake, mut steer) = (None, None, None);
            for f in &frames {
                let msg = codec::decode(f);
                prop_assert!(msg.is_ok(), "emitted an undecodable frame {f}: {msg:?}");
                match msg.unwrap() {
                    Message::PedalCmd(c) if c.flags.enable => {
                        prop_assert!(c.ratio.is_finite() && c.ratio >= 0.0);
                        match c.pedal {
                            Pedal::Accel => accel = Some(c.ratio),
                            Pedal::Brake => brake = Some(c.ratio),
                        }
                    }
                    Message::SteeringCmd(c) if c.flags.enable => {
                        prop_assert!(c.position_rad.abs() <= max_pos + Q, "position {}", c.position_rad);
                        prop_assert!(c.rotation_rate_rps <= max_rate + Q, "rotation rate {}", c.rotation_rate_rps);
                        steer = Some(c.position_rad);
                    }
                    // A gear other than the engaged one: only at a standstill with the brake held.
                    Message::ShiftCmd(c) if c.flags.enable && Some(c.gear) != engaged_gear => {
                        prop_assert!(s.speed_mps.abs() < cfg.standstill_mps, "shift at {} m/s", s.speed_mps);
                        prop_assert!(prev_brake >= cfg.shift_brake, "shift without the brake held");
                        prop_assert!(brake.is_some_and(|b| b >= cfg.shift_brake));
                    }
                    _ => {}
                }
            }
            let (a, b) = (accel.unwrap_or(0.0), brake.unwrap_or(0.0));
            prop_assert!(b <= 1.0 && a <= cfg.max_accel_pedal + 1e-9, "accel {a} brake {b}");
            prop_assert!(!(a > 0.0 && b > 0.0), "both pedals: accel {a} brake {b}");
            if a > 0.0 {
                prop_assert!(!s.estop && !s.safe_state, "throttle during e-stop / safe state");
                prop_assert!(last_valid.is_some_and(|v| k - v <= deadman_steps), "throttle past the deadman");
                let gear = rig.sim.actuators().gear;
                let along = if gear == Some(Gear::Reverse) { -s.speed_mps } else { s.speed_mps };
                let cap = if gear == Some(Gear::Reverse) { ugv.max_reverse_speed_mps } else { ugv.max_speed_mps };
                prop_assert!(along < cap, "throttle at {along} m/s, cap {cap}");
            }
            if brake.is_some() && (s.estop || s.safe_state || s.command.is_some_and(|c| !c.is_finite())) {
                prop_assert!(b >= cfg.deadman_brake, "brake {b} while it must hold");
            }
            match (steer, prev_steer) {
                (Some(p), Some((pp, pr))) => {
                    let rate = (p - pp) / dt;
                    prop_assert!(rate.abs() <= max_rate + Q / dt, "steering rate {rate}");
                    if let Some(pr) = pr {
                        let da = (rate - pr).abs();
                        prop_assert!(da <= max_accel * dt + 2.0 * Q / dt, "steering accel {}", da / dt);
                    }
                    prev_steer = Some((p, Some(rate)));
                }
                // After a gap the rate is unknown: check acceleration from the next pair on.
                (Some(p), None) => prev_steer = Some((p, None)),
                (None, _) => prev_steer = None,
            }
            prev_brake = b;
        }
    }
}

// The property above would pass for a core that never moves anything; these pin that it does.
#[test]
fn the_envelope_drives_steers_shifts_and_brakes_overspeed() {
    let mut rig = Rig::new(SimPacmodScript::default());
    let go = support::cmd(1.0, 0.3);
    rig.engage(Some(go));
    rig.steps(3, Some(go));
    assert_eq!(rig.sim.actuators().gear, Some(Gear::Forward), "did not shift out of park");
    rig.steps(30, Some(go));
    let a = rig.sim.actuators();
    assert!(a.accel > 0.0 && a.brake == 0.0, "{a:?}");
    assert!(a.steering_wheel_rad > 0.0, "wheel did not turn: {a:?}");
    // Overspeed: above the 2 m/s cap, however much is asked.
    rig.sim.script.speed_mps = Some(2.5);
    rig.steps(2, Some(support::cmd(10.0, 0.3)));
    let a = rig.sim.actuators();
    assert!(a.accel == 0.0 && a.brake > 0.0, "{a:?}");
    // Reverse: stop, brake, then shift.
    rig.sim.script.speed_mps = Some(0.0);
    rig.steps(5, Some(support::cmd(-0.5, 0.0)));
    assert_eq!(rig.sim.actuators().gear, Some(Gear::Reverse));
    rig.steps(5, Some(support::cmd(-0.5, 0.0)));
    assert!(rig.sim.actuators().accel > 0.0);
}
