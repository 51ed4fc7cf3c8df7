//! Emergency braking in a lock-step mission: a wall that the given map does not know and
//! only the LiDAR sees. Without the emergency brake the cart drives into it at cruise speed
//! (the judge reports the collision); with it, the cart stops short of it, recovery marks
//! where it could not pass, and the cart goes round to the victim without contact.

use std::path::Path;

use glide_sim::{run_mission, Failure, RunOptions, Setting, SimConfig, TruthGrid, World};

/// Open ground with a 1 m thick, 8 m wide wall across the straight way from the start to the
/// victim, 22 m ahead.
fn world() -> World {
    let src = r#"
name = "unmapped-wall"
bounds_m = [70.0, 40.0]

[start]
x = 8.0
y = 20.0
heading_deg = 0.0

[[victims]]
x = 60.0
y = 20.0

[[obstacles]]
center = [32.0, 20.0]
size = [1.0, 8.0]
yaw_deg = 0.0
"#;
    World::parse(Path::new("unmapped-wall.toml"), src).unwrap()
}

fn cfg(brake: bool) -> SimConfig {
    // GT: the map is given at the start, without the wall; the LiDAR's points reach only the
    // emergency brake, so nothing but the brake knows the wall is there.
    let mut cfg =
        SimConfig { setting: Setting::Gt, start_jitter_m: 0.0, unmapped_obstacles: vec![0], ..SimConfig::default() };
    cfg.ugv.cores.emergency_brake.enabled = brake;
    cfg
}

#[test]
fn a_wall_the_map_does_not_know_is_braked_for_before_contact() {
    let w = world();
    let truth = TruthGrid::new(&w, 0.5);
    let (without, _) = run_mission(&w, &truth, &cfg(false), RunOptions::default());
    assert_eq!(without.failure, Some(Failure::Collision), "without the brake it drives into the wall: {without:?}");
    assert!(without.end_speed_mps > 1.5 && without.duration_s < 30.0, "at cruise speed: {without:?}");

    let (with, _) = run_mission(&w, &truth, &cfg(true), RunOptions::default());
    assert!(with.success, "no collision, and the victim reached round the wall: {with:?}");
    assert!(with.emergency_brakes >= 1 && with.recovery_requests >= 1, "{with:?}");
}
