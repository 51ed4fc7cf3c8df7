//! Lock-step missions end to end: determinism, the Local trap, the drive chain's safety.

use std::path::Path;

use glide_messages::geometry::Pose2;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;
use glide_sim::drive::DriveChain;
use glide_sim::{run_mission, Failure, PerceptionMode, RunOptions, Setting, SimConfig, TruthGrid, World};

fn world(name: &str) -> World {
    World::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds").join(name)).unwrap()
}

fn run(w: &World, setting: Setting, seed: u64) -> glide_sim::MissionResult {
    let cfg = SimConfig { setting, seed, ..SimConfig::default() };
    run_mission(w, &TruthGrid::new(w, 0.5), &cfg, RunOptions::default()).0
}

#[test]
fn a_seed_fixes_a_trial_to_the_bit() {
    let w = world("default.toml");
    let cfg = SimConfig { seed: 11, perception: PerceptionMode::Field, ..SimConfig::default() };
    let truth = TruthGrid::new(&w, 0.5);
    let opts = RunOptions { trace: true, can_log: true };
    let (a, ta) = run_mission(&w, &truth, &cfg, opts);
    let (b, tb) = run_mission(&w, &truth, &cfg, opts);
    assert_eq!(a, b, "same seed, same result, trajectory hash included");
    assert_eq!(ta.ugv, tb.ugv);
    assert_eq!(ta.can_log, tb.can_log, "even the CAN log");
    let (c, _) = run_mission(&w, &truth, &SimConfig { seed: 12, ..cfg }, RunOptions::default());
    assert_ne!(a.trajectory_hash, c.trajectory_hash, "another seed is another trial");
}

#[test]
fn on_the_u_corridor_glide_succeeds_and_local_is_trapped() {
    let w = world("u-corridor.toml");
    let glide = run(&w, Setting::Glide, 1);
    assert!(glide.success, "{glide:?}");
    assert!(glide.obstacle_reports > 0 && glide.scout_setpoints > 0, "the scout flew by MAVLink and reported");
    let local = run(&w, Setting::Local, 1);
    assert!(!local.success || local.duration_s > 1.5 * glide.duration_s, "local: {local:?}\nglide: {glide:?}");
}

#[test]
fn gt_reaches_the_victim_without_a_scout() {
    let w = world("linear-barrier.toml");
    let gt = run(&w, Setting::Gt, 2);
    assert!(gt.success, "{gt:?}");
    assert_eq!(gt.scout_distance_m, 0.0);
    assert!(gt.distance_m > w.start.position().distance(w.victims[0]), "it drove around the barrier");
}

#[test]
fn field_perception_gates_tilted_frames_and_ideal_does_not() {
    let w = world("default.toml");
    let truth = TruthGrid::new(&w, 0.5);
    let field = SimConfig { perception: PerceptionMode::Field, seed: 3, ..SimConfig::default() };
    let (f, _) = run_mission(&w, &truth, &field, RunOptions::default());
    let (i, _) =
        run_mission(&w, &truth, &SimConfig { perception: PerceptionMode::Ideal, ..field }, RunOptions::default());
    assert_eq!(i.gated_frames, 0);
    assert!(f.gated_frames > 0, "the scout leans past 15° while it accelerates: {f:?}");
    assert_ne!(f.trajectory_hash, i.trajectory_hash);
}

#[test]
fn the_can_log_is_candump_format_in_simulated_time() {
    let w = world("default.toml");
    let cfg = SimConfig { timeout_s: 5.0, tour_time_factor: 1.0, ..SimConfig::default() };
    let cfg = SimConfig { setting: Setting::Gt, ..cfg };
    let (r, t) = run_mission(&w, &TruthGrid::new(&w, 0.5), &cfg, RunOptions { trace: false, can_log: true });
    assert_eq!(r.failure, Some(Failure::Timeout), "the limit is the longer of 5 s and the tour: {r:?}");
    let log = String::from_utf8(t.can_log.unwrap()).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert!(lines.len() as u64 > r.can_frames, "commands and reports are both logged");
    let first = lines[0];
    assert!(first.starts_with("(0.") && first.contains(" simcan0 ") && first.contains('#'), "{first}");
    let last_t: f64 = lines.last().unwrap()[1..].split(')').next().unwrap().parse().unwrap();
    assert!((last_t - r.duration_s).abs() < 0.2, "stamped in simulated time: {last_t} vs {}", r.duration_s);
}

/// Engage and drive ahead for `steps` periods of 50 ms.
fn drive_ahead(chain: &mut DriveChain, steps: u64) -> u64 {
    for k in 0..steps {
        let now = k * 50_000;
        let cmd = ControlCommand { stamp_us: now, target_speed_mps: 1.5, road_wheel_angle_rad: 0.0, brake: 0.0 };
        chain.step(now, 0.05, Some(cmd), true);
    }
    steps * 50_000
}

#[test]
fn pacmod_reverts_to_manual_when_the_drive_by_wire_process_stops() {
    let mut chain = DriveChain::new(Default::default(), UgvParams::default(), Pose2::new(0.0, 0.0, 0.0), false);
    let t = drive_ahead(&mut chain, 100);
    assert!(chain.pacmod_enabled(), "engaged and driving");
    assert!(chain.vehicle.speed_mps > 1.0, "{}", chain.vehicle.speed_mps);
    // The process dies: no more frames. Within PACMOD's ~100 ms timeout it is manual.
    for k in 0..3 {
        chain.step_without_controller(t + k * 50_000, 0.05);
    }
    assert!(!chain.pacmod_enabled(), "manual after 150 ms without commands");
    let a = chain.actuation();
    assert_eq!((a.accel, a.brake), (0.0, 0.0), "manual on an unmanned cart: nobody brakes");
    assert!(chain.vehicle.speed_mps > 0.5, "so it coasts: the physical e-stop must stay armed");
}

#[test]
fn the_deadman_brakes_actively_while_staying_enabled_when_commands_stop() {
    let mut chain = DriveChain::new(Default::default(), UgvParams::default(), Pose2::new(0.0, 0.0, 0.0), false);
    let t = drive_ahead(&mut chain, 100);
    let v0 = chain.vehicle.speed_mps;
    // The controller goes silent but the drive-by-wire core keeps running.
    for k in 0..40 {
        chain.step(t + k * 50_000, 0.05, None, true);
    }
    assert!(chain.pacmod_enabled(), "still enabled: disabling would release the brake");
    assert!(chain.actuation().brake >= 0.69, "deadman brake: {:?}", chain.actuation());
    assert!(chain.vehicle.speed_mps < 0.05 && v0 > 1.0, "stopped: {}", chain.vehicle.speed_mps);
}

#[test]
fn the_flow_does_not_depend_on_the_order_nodes_are_processed_in() {
    // Same-instant deliveries to different cores, processed in 20 shuffled node orders: every
    // core sees the same inputs, so the trial is the same to the bit.
    let w = world("u-corridor.toml");
    let truth = TruthGrid::new(&w, 0.5);
    let cfg = SimConfig { seed: 4, perception: PerceptionMode::Field, ..SimConfig::default() };
    let (base, _) = run_mission(&w, &truth, &cfg, RunOptions::default());
    assert!(base.success && base.replans > 0, "{base:?}");
    for seed in 0..20 {
        let permuted = SimConfig { permute_seed: Some(seed), ..cfg.clone() };
        let (r, _) = run_mission(&w, &truth, &permuted, RunOptions::default());
        assert_eq!(r, base, "node order from seed {seed}");
    }
}
