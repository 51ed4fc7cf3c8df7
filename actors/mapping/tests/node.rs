//! The mapping node as a step function: one `(now_us, msg)` at a time, the window emitted
//! on a pose when it changed, rejected inputs returned, blocking areas held on the time
//! each message is handled at.

mod support;

use glide_mapping::evidence::Source;
use glide_mapping::node::{GridUpdate, MappingMsg, MappingNode};
use glide_mapping::{LidarWindow, MapInputError, MappingConfig};
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{ObservedArea, ObstacleClass, ObstacleReport};
use glide_params::UgvParams;
use support::{meta, square, S};

fn node() -> MappingNode {
    MappingNode::new(MappingConfig::default(), &UgvParams::default())
}

fn wall(footprint: Vec<Point2>) -> MappingMsg {
    MappingMsg::Obstacle(ObstacleReport { meta: meta(), footprint, class: ObstacleClass::Wall, confidence: 1.0 })
}

/// A LiDAR window of `half` metres around `(cx, cy)` in which every cell is seen free.
fn all_free(cx: f64, cy: f64, half: f64) -> LidarWindow {
    let n = (2.0 * half / 0.5) as u32;
    let g = GridGeometry { origin: Point2::new(cx - half, cy - half), resolution_m: 0.5, width: n, height: n };
    LidarWindow { geometry: g, cells: vec![CellState::Free as u8; g.len()] }
}

/// Feed one message and return what it emitted (and the input's result).
fn step(n: &mut MappingNode, now_us: u64, msg: MappingMsg) -> (Result<(), MapInputError>, Vec<GridUpdate>) {
    let mut out = Vec::new();
    let r = n.handle(now_us, msg, &mut |u| out.push(u));
    (r, out)
}

fn state_in(u: &GridUpdate, p: Point2) -> CellState {
    let (x, y) = u.geometry.cell_of(p).unwrap();
    CellState::from_byte(u.cells[u.geometry.index(x, y)])
}

#[test]
fn inputs_then_a_pose_emit_one_update_and_a_second_pose_none() {
    let mut n = node();
    let wall_at_5 = vec![Point2::new(5.0, -1.0), Point2::new(6.0, -1.0), Point2::new(6.0, 1.0), Point2::new(5.0, 1.0)];
    let (r, out) = step(&mut n, 1, wall(wall_at_5));
    assert_eq!(r, Ok(()));
    assert!(out.is_empty(), "only a pose publishes");
    let (r, out) = step(&mut n, 2, MappingMsg::Lidar(all_free(-10.0, -10.0, 2.0)));
    assert_eq!(r, Ok(()));
    assert!(out.is_empty());

    let (r, out) = step(&mut n, 3, MappingMsg::Pose(Pose2::default()));
    assert_eq!(r, Ok(()));
    assert_eq!(out.len(), 1);
    let u = &out[0];
    assert_eq!(state_in(u, Point2::new(5.5, 0.0)), CellState::Occupied);
    assert!(u.change.new_obstacles);
    assert_eq!(u.geometry, n.mapper().view().geometry);
    assert_eq!(&u.cells[..], n.mapper().view().cells);

    let (r, out) = step(&mut n, 4, MappingMsg::Pose(Pose2::default()));
    assert_eq!(r, Ok(()));
    assert!(out.is_empty(), "the second pose changed nothing");
}

#[test]
fn rejected_inputs_are_errors_and_change_nothing() {
    let mut n = node();
    let (_, out) = step(&mut n, 0, MappingMsg::Pose(Pose2::default()));
    assert!(out.len() <= 1);
    let tiles = n.mapper().map().tile_count();
    let cells = n.mapper().view().cells.to_vec();

    let mut nan = square(3.0, 0.0, 1.0);
    nan[1].x = f64::NAN;
    let mut short = all_free(0.0, 0.0, 2.0);
    short.cells.pop();
    let bad = [
        (wall(vec![]), MapInputError::TooFewVertices(0)),
        (MappingMsg::Observed(ObservedArea { meta: meta(), footprint: nan.clone() }), MapInputError::NonFinite),
        (MappingMsg::Lidar(short), MapInputError::BadWindow("cell buffer does not match the geometry")),
        (MappingMsg::Blocked { footprint: nan, hold_us: S }, MapInputError::NonFinite),
        (
            MappingMsg::Blocked { footprint: square(0.0, 0.0, 1.0)[..2].to_vec(), hold_us: S },
            MapInputError::TooFewVertices(2),
        ),
    ];
    for (k, (msg, want)) in bad.into_iter().enumerate() {
        let (r, out) = step(&mut n, 1 + k as u64, msg);
        assert_eq!(r, Err(want));
        assert!(out.is_empty());
    }
    assert_eq!(n.mapper().map().tile_count(), tiles);
    assert_eq!(n.mapper().map().next_release_us(), None, "no hold was started");
    let (r, out) = step(&mut n, 10, MappingMsg::Pose(Pose2::default()));
    assert_eq!(r, Ok(()));
    assert!(out.is_empty(), "the rejected inputs left the window as it was");
    assert_eq!(n.mapper().view().cells, &cells[..]);
}

#[test]
fn a_blocked_area_is_held_across_lidar_free_windows_then_cleared() {
    let mut n = node();
    let area = square(6.0, 0.0, 1.0);
    let probe = Point2::new(6.25, 0.25);
    let scan = all_free(0.0, 0.0, 12.0);
    // The LiDAR has seen the area free: that is why the planner drove in.
    for k in 0..20 {
        assert_eq!(step(&mut n, k, MappingMsg::Lidar(scan.clone())).0, Ok(()));
    }
    let (_, out) = step(&mut n, 20, MappingMsg::Pose(Pose2::default()));
    assert_eq!(state_in(out.last().unwrap(), probe), CellState::Free);

    // Stuck at t0: the area is held occupied for the whole hold, whatever the LiDAR sees.
    let (t0, hold) = (100 * S, 8 * S);
    assert_eq!(step(&mut n, t0, MappingMsg::Blocked { footprint: area.clone(), hold_us: hold }).0, Ok(()));
    assert_eq!(n.mapper().map().next_release_us(), Some(t0 + hold));
    let (_, out) = step(&mut n, t0, MappingMsg::Pose(Pose2::default()));
    assert_eq!(out.len(), 1, "blocking changes the window");
    assert!(out[0].change.new_obstacles);
    assert_eq!(state_in(&out[0], probe), CellState::Occupied);

    let mut t = t0 + S / 10;
    while t < t0 + hold {
        assert_eq!(step(&mut n, t, MappingMsg::Lidar(scan.clone())).0, Ok(()));
        let (_, out) = step(&mut n, t, MappingMsg::Pose(Pose2::default()));
        assert!(out.iter().all(|u| state_in(u, probe) == CellState::Occupied));
        assert_eq!(n.mapper().view().state_at(probe), CellState::Occupied, "at t0 + {} us", t - t0);
        assert!(n.mapper().map().blocked(n.mapper().map().cell_of(probe)));
        t += S / 10;
    }

    // The hold ends with the first input handled at or after t0 + hold; the LiDAR's misses
    // then clear the cells as for any LiDAR obstacle (ten windows from the upper clamp).
    let mut last = None;
    for k in 0..10 {
        assert_eq!(step(&mut n, t0 + hold + k, MappingMsg::Lidar(scan.clone())).0, Ok(()));
        let (_, out) = step(&mut n, t0 + hold + k, MappingMsg::Pose(Pose2::default()));
        last = out.last().cloned().or(last);
    }
    assert!(!n.mapper().map().blocked(n.mapper().map().cell_of(probe)));
    assert_eq!(n.mapper().map().next_release_us(), None);
    let last = last.expect("the cleared cells change the window");
    assert_eq!(state_in(&last, probe), CellState::Free);
}

#[test]
fn blocked_areas_are_held_from_the_time_they_are_handled_at() {
    let mut n = node();
    // Held for ever, and held for no time (the next input's time releases it).
    assert_eq!(
        step(&mut n, 5 * S, MappingMsg::Blocked { footprint: square(8.0, 0.0, 1.0), hold_us: u64::MAX }).0,
        Ok(())
    );
    assert_eq!(step(&mut n, 5 * S, MappingMsg::Blocked { footprint: square(-8.0, 0.0, 1.0), hold_us: 0 }).0, Ok(()));
    let free = all_free(0.0, 0.0, 15.0);
    for k in 0..12 {
        assert_eq!(step(&mut n, 5 * S + 1 + k, MappingMsg::Lidar(free.clone())).0, Ok(()));
    }
    let (_, out) = step(&mut n, 6 * S, MappingMsg::Pose(Pose2::default()));
    let u = out.last().expect("the pose publishes the window");
    assert_eq!(state_in(u, Point2::new(8.25, 0.25)), CellState::Occupied, "held through twelve LiDAR windows");
    assert_eq!(state_in(u, Point2::new(-7.75, 0.25)), CellState::Free, "released, then cleared by the LiDAR");
    assert!(u.change.new_obstacles);
}

#[test]
fn a_map_seeded_through_mapper_mut_is_emitted_on_the_next_pose() {
    let mut n = node();
    n.mapper_mut().map_mut().add_obstacle_polygon(&square(4.0, 4.0, 1.0), Source::Lidar).unwrap();
    let (_, out) = step(&mut n, 0, MappingMsg::Pose(Pose2::default()));
    assert_eq!(out.len(), 1);
    assert_eq!(state_in(&out[0], Point2::new(4.25, 4.25)), CellState::Occupied);
}

/// A mission's worth of mixed inputs, including rejected ones, poses that move the window
/// and a blocking hold that ends part-way.
fn script() -> Vec<(u64, MappingMsg)> {
    let mut msgs = Vec::new();
    let mut t = 0;
    for k in 0..60u32 {
        t += S / 10;
        let x = f64::from(k) * 0.7;
        let pose = Pose2 { x, y: 0.3 * x, ..Pose2::default() };
        match k % 6 {
            0 => msgs.push((t, wall(square(x + 9.0, 3.0, 0.8)))),
            1 => msgs.push((t, MappingMsg::Observed(ObservedArea { meta: meta(), footprint: square(x, 0.0, 20.0) }))),
            2 => msgs.push((t, MappingMsg::Lidar(all_free(x, 0.3 * x, 5.0)))),
            3 if k == 15 => {
                msgs.push((t, MappingMsg::Blocked { footprint: square(x + 3.0, 0.3 * x, 1.0), hold_us: 2 * S }))
            }
            3 => msgs.push((t, wall(vec![]))),
            _ => {}
        }
        msgs.push((t, MappingMsg::Pose(pose)));
    }
    msgs
}

#[test]
fn the_same_inputs_give_the_same_emissions() {
    let run = |msgs: Vec<(u64, MappingMsg)>| {
        let mut n = node();
        let mut emitted = Vec::new();
        let results: Vec<_> = msgs.into_iter().map(|(t, m)| n.handle(t, m, &mut |u| emitted.push(u))).collect();
        (results, emitted)
    };
    let (ra, ea) = run(script());
    let (rb, eb) = run(script());
    assert!(ea.len() > 10, "the script moves the window: {} updates", ea.len());
    assert!(ra.iter().any(|r| r.is_err()), "the script holds rejected inputs");
    assert_eq!(ra, rb);
    assert_eq!(ea, eb);
}
