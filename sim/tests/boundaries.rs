//! The mission's boundaries in the lock-step simulator: the operating area the ground
//! vehicle never leaves, victims it cannot reach (reported, given up, the cart stopped),
//! victims it cannot get close to (reached from the closest drivable pose), each checked
//! by the judge on the true world.

use std::path::Path;

use glide_sim::{run_mission, MissionResult, PerceptionMode, RunOptions, Setting, SimConfig, TruthGrid, World};

/// A 60 m x 60 m world starting at (30, 50), heading `heading_deg`, with one victim at
/// `victim` and the obstacles given as `[[obstacles]]` tables.
fn world(name: &str, heading_deg: f64, victim: [f64; 2], obstacles: &str) -> World {
    let src = format!(
        "name = \"{name}\"\nbounds_m = [60.0, 60.0]\n[start]\nx = 30.0\ny = 50.0\nheading_deg = {heading_deg}\n\
         [[victims]]\nx = {}\ny = {}\n{obstacles}",
        victim[0], victim[1]
    );
    World::parse(Path::new(name), &src).unwrap()
}

fn run(w: &World, setting: Setting, perception: PerceptionMode) -> MissionResult {
    let cfg = SimConfig { setting, perception, start_jitter_m: 0.0, ..SimConfig::default() };
    run_mission(w, &TruthGrid::new(w, 0.5), &cfg, RunOptions::default()).0
}

const FULL_WIDTH_WALL: &str = "[[obstacles]]\ncenter = [30.0, 30.0]\nsize = [60.0, 1.5]\n";

#[test]
fn a_wall_across_the_whole_area_makes_the_victim_unreachable_and_the_cart_stops_inside() {
    for heading in [-90.0, 0.0] {
        let w = world("full-width-wall", heading, [30.0, 10.0], FULL_WIDTH_WALL);
        for setting in [Setting::Gt, Setting::Glide] {
            let r = run(&w, setting, PerceptionMode::Ideal);
            let case = format!("{setting:?} heading {heading}: {r:?}");
            // A success here is the judge agreeing: no true way existed, and the vehicle
            // stayed inside the area and hit nothing.
            assert!(r.success, "{case}");
            assert_eq!((r.victims_unreachable, r.victims_reached), (1, 0), "{case}");
            assert!(r.duration_s < 0.25 * r.time_limit_s, "given up well before the limit: {case}");
            assert!(r.end_speed_mps.abs() < 0.05, "stopped: {case}");
            assert!(r.replans < 30, "no replanning storm while no path exists: {case}");
        }
    }
}

#[test]
fn a_boxed_in_victim_is_reported_unreachable_with_few_replans() {
    let walls = "[[obstacles]]\ncenter = [30.0, 25.0]\nsize = [12.0, 1.5]\n\
                 [[obstacles]]\ncenter = [30.0, 15.0]\nsize = [12.0, 1.5]\n\
                 [[obstacles]]\ncenter = [24.75, 20.0]\nsize = [8.5, 1.5]\nyaw_deg = 90.0\n\
                 [[obstacles]]\ncenter = [35.25, 20.0]\nsize = [8.5, 1.5]\nyaw_deg = 90.0\n";
    let w = world("boxed-in", -90.0, [30.0, 20.0], walls);
    for setting in [Setting::Gt, Setting::Glide] {
        let r = run(&w, setting, PerceptionMode::Ideal);
        assert!(r.success && r.victims_unreachable == 1, "{setting:?}: {r:?}");
        assert!(r.replans < 30, "{setting:?}: {r:?}");
    }
}

#[test]
fn a_victim_a_metre_from_a_wall_is_reached_with_any_map_and_perception() {
    let wall = "[[obstacles]]\ncenter = [30.0, 18.25]\nsize = [12.0, 1.5]\n";
    let w = world("beside-a-wall", -90.0, [30.0, 20.0], wall);
    for setting in [Setting::Gt, Setting::Glide] {
        for perception in [PerceptionMode::Ideal, PerceptionMode::Field] {
            let r = run(&w, setting, perception);
            assert!(r.success && r.victims_reached == 1, "{setting:?} {perception:?}: {r:?}");
        }
    }
}

#[test]
fn a_victim_in_a_slot_too_narrow_for_the_cart_is_reached_at_a_standoff() {
    // A 2 m slot open to the west; the cart (1.5 m wide, plus its margins) cannot enter.
    let slot = "[[obstacles]]\ncenter = [33.0, 18.5]\nsize = [14.0, 1.0]\n\
                [[obstacles]]\ncenter = [33.0, 21.5]\nsize = [14.0, 1.0]\n\
                [[obstacles]]\ncenter = [40.5, 20.0]\nsize = [1.0, 4.0]\n";
    let src = format!(
        "name = \"slot\"\nbounds_m = [60.0, 60.0]\n[start]\nx = 15.0\ny = 35.0\nheading_deg = -45.0\n\
         [[victims]]\nx = 28.0\ny = 20.0\n{slot}"
    );
    let w = World::parse(Path::new("slot"), &src).unwrap();
    let r = run(&w, Setting::Gt, PerceptionMode::Ideal);
    // Success means the judge found no drivable pose within the arrival radius.
    assert!(r.success && r.standoff_arrivals == 1, "{r:?}");
}

#[test]
fn a_world_may_bound_its_area_tighter_than_its_bounds() {
    // The area leaves out the band beyond x = 40 and the way around the wall's east end
    // with it.
    let src = concat!(
        "name = \"narrow\"\nbounds_m = [60.0, 60.0]\narea = [[0.0, 0.0], [40.0, 0.0], [40.0, 60.0], [0.0, 60.0]]\n",
        "[start]\nx = 30.0\ny = 50.0\nheading_deg = -90.0\n[[victims]]\nx = 30.0\ny = 10.0\n",
        "[[obstacles]]\ncenter = [20.0, 30.0]\nsize = [40.0, 1.5]\n"
    );
    let w = World::parse(Path::new("narrow"), src).unwrap();
    let r = run(&w, Setting::Gt, PerceptionMode::Ideal);
    assert!(r.success && r.victims_unreachable == 1, "{r:?}");
    let open = World { area: glide_sim::world::bounds_area(w.bounds_m), ..w.clone() };
    let r = run(&open, Setting::Gt, PerceptionMode::Ideal);
    assert!(r.success && r.victims_reached == 1, "with the whole bounds it drives around: {r:?}");
}
