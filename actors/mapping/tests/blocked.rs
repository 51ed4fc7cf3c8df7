//! Blocking areas: what immobilised the vehicle, held occupied against every miss for the
//! hold, then released to the ordinary evidence rules.

mod support;

use glide_mapping::{CellIndex, LidarWindow, MapInputError, Mapper, MappingConfig, TILE_CELLS};
use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{ObservedArea, ObstacleClass, ObstacleReport, MAX_POLYGON_VERTICES};
use glide_params::UgvParams;
use support::{meta, square, S};

fn mapper() -> Mapper {
    Mapper::new(MappingConfig::default(), &UgvParams::default())
}

/// The rectangle from `near` to `far` metres ahead of `(x, y)` along `heading`, `half` to
/// each side, corners counter-clockwise (the recovery watchdog's blocking area).
fn ahead_of(x: f64, y: f64, heading: f64, near: f64, far: f64, half: f64) -> Vec<Point2> {
    let (s, c) = heading.sin_cos();
    let at = |along: f64, left: f64| Point2::new(x + c * along - s * left, y + s * along + c * left);
    vec![at(near, -half), at(far, -half), at(far, half), at(near, half)]
}

/// The map cells whose centre lies strictly inside the convex counter-clockwise polygon,
/// found by brute force over its bounding box; and those whose centre lies outside it.
fn cells_split(m: &Mapper, poly: &[Point2]) -> (Vec<CellIndex>, Vec<CellIndex>) {
    let inside = |p: Point2| {
        (0..poly.len()).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) > 1e-9
        })
    };
    let (lo, hi) = poly.iter().fold((poly[0], poly[0]), |(lo, hi), p| {
        (Point2::new(lo.x.min(p.x), lo.y.min(p.y)), Point2::new(hi.x.max(p.x), hi.y.max(p.y)))
    });
    let (a, b) = (m.map().cell_of(lo), m.map().cell_of(hi));
    let (mut yes, mut no) = (Vec::new(), Vec::new());
    for y in a.1 - 1..=b.1 + 1 {
        for x in a.0 - 1..=b.0 + 1 {
            if inside(m.map().center_of((x, y))) {
                yes.push((x, y));
            } else {
                no.push((x, y));
            }
        }
    }
    (yes, no)
}

/// A LiDAR window of `half` metres around `(cx, cy)` in which every cell is seen free.
fn all_free(cx: f64, cy: f64, half: f64) -> LidarWindow {
    let n = (2.0 * half / 0.5) as u32;
    let g = GridGeometry { origin: Point2::new(cx - half, cy - half), resolution_m: 0.5, width: n, height: n };
    LidarWindow { geometry: g, cells: vec![CellState::Free as u8; g.len()] }
}

fn observed(poly: Vec<Point2>) -> ObservedArea {
    ObservedArea { meta: meta(), footprint: poly }
}

#[test]
fn blocked_cells_stay_occupied_for_the_whole_hold_then_lidar_clears_them() {
    let mut m = mapper();
    m.refresh(Point2::default());
    // The cart at (4, 2) heading 30°, stuck: the area 3.0..4.5 m ahead, 1 m to each side.
    let area = ahead_of(4.0, 2.0, 30f64.to_radians(), 3.0, 4.5, 1.0);
    let (cells, outside) = cells_split(&m, &area);
    assert!(cells.len() >= 8, "{} cells", cells.len());
    // The LiDAR has seen the whole area free many times: that is why the planner drove in.
    let scan = all_free(6.0, 5.0, 6.0);
    for _ in 0..20 {
        m.add_lidar(&scan).unwrap();
    }
    assert!(cells.iter().all(|&c| m.map().state(c) == CellState::Free));
    m.refresh(Point2::default());

    let (t0, hold) = (100 * S, 8 * S);
    m.add_blocked(&area, t0, hold).unwrap();
    assert_eq!(m.map().next_release_us(), Some(t0 + hold));
    for &c in &cells {
        assert_eq!(m.map().state(c), CellState::Occupied, "{c:?} occupied at once");
        assert!(m.map().blocked(c) && m.map().lidar_occupied(c));
        assert_eq!(m.map().log_odds(c), 3.5);
    }
    assert!(outside.iter().all(|&c| !m.map().blocked(c)), "only centres inside are held");
    let change = m.refresh(Point2::default()).expect("blocking changes the window");
    assert!(change.new_obstacles);
    for &c in &cells {
        assert_eq!(m.view().state_at(m.map().center_of(c)), CellState::Occupied);
    }

    // The whole hold at 10 Hz: an all-free LiDAR window every step, an aerial observed-free
    // footprint over the area every fifth.
    let mut t = t0;
    while t < t0 + hold {
        m.advance(t);
        m.add_lidar(&scan).unwrap();
        if (t - t0) % (S / 2) == 0 {
            m.add_observed_area(&observed(square(6.0, 5.0, 25.0))).unwrap();
        }
        m.refresh(Point2::default());
        for &c in &cells {
            assert_eq!(m.map().state(c), CellState::Occupied, "{c:?} at t0 + {} us", t - t0);
            assert_eq!(m.view().state_at(m.map().center_of(c)), CellState::Occupied);
            assert!(m.map().blocked(c));
        }
        t += S / 10;
    }
    m.advance(t0 + hold - 1);
    assert!(cells.iter().all(|&c| m.map().blocked(c)), "held until t0 + hold");

    // The hold ends: the flag goes, the belief stays.
    m.advance(t0 + hold);
    assert_eq!(m.map().next_release_us(), None);
    for &c in &cells {
        assert!(!m.map().blocked(c));
        assert_eq!(m.map().state(c), CellState::Occupied, "release alone changes no state");
    }
    assert!(m.refresh(Point2::default()).is_none(), "release is no map change");
    // Aerial free alone does not clear the vehicle's own evidence ...
    for _ in 0..20 {
        m.add_observed_area(&observed(square(6.0, 5.0, 25.0))).unwrap();
    }
    assert!(cells.iter().all(|&c| m.map().state(c) == CellState::Occupied));
    // ... LiDAR misses do, as for any LiDAR obstacle: ten windows from the upper clamp.
    for _ in 0..9 {
        m.add_lidar(&scan).unwrap();
    }
    assert!(cells.iter().all(|&c| m.map().state(c) != CellState::Occupied));
    m.add_lidar(&scan).unwrap();
    assert!(cells.iter().all(|&c| m.map().state(c) == CellState::Free));
    let change = m.refresh(Point2::default()).expect("the cleared cells change the window");
    assert!(!change.new_obstacles);
    for &c in &cells {
        assert_eq!(m.view().state_at(m.map().center_of(c)), CellState::Free);
    }
}

#[test]
fn hits_still_apply_while_held() {
    let mut m = mapper();
    let area = square(0.0, 0.0, 1.0);
    m.add_blocked(&area, 0, 10 * S).unwrap();
    let report =
        ObstacleReport { meta: meta(), footprint: area.clone(), class: ObstacleClass::Rubble, confidence: 1.0 };
    m.add_obstacle_report(&report).unwrap();
    let c = m.map().cell_of(Point2::new(0.25, 0.25));
    assert_eq!((m.map().state(c), m.map().log_odds(c)), (CellState::Occupied, 3.5));
    assert!(m.map().blocked(c));
}

#[test]
fn refresh_after_blocking_reports_new_obstacles_even_where_already_occupied() {
    let mut m = mapper();
    m.refresh(Point2::default());
    let area = square(5.0, 0.0, 1.0);
    let report =
        ObstacleReport { meta: meta(), footprint: area.clone(), class: ObstacleClass::Rubble, confidence: 1.0 };
    m.add_obstacle_report(&report).unwrap();
    assert!(m.refresh(Point2::default()).unwrap().new_obstacles);
    assert!(m.refresh(Point2::default()).is_none());
    m.add_blocked(&area, 0, S).unwrap();
    let change = m.refresh(Point2::default()).expect("being stuck there is news to the planner");
    assert!(change.new_obstacles);
    let (x, y) = m.view().geometry.cell_of(Point2::new(5.0, 0.0)).unwrap();
    assert!(change.changed.contains(x, y));
}

#[test]
fn overlapping_holds_are_released_each_at_its_own_time() {
    let mut m = mapper();
    m.add_blocked(&square(0.0, 0.0, 1.0), 0, 2 * S).unwrap();
    m.add_blocked(&square(1.0, 0.0, 1.0), S, 5 * S).unwrap();
    assert_eq!(m.map().next_release_us(), Some(2 * S));
    let (only_first, both, only_second) = ((-0.75, 0.25), (0.25, 0.25), (1.75, 0.25));
    let blocked = |m: &Mapper, (x, y): (f64, f64)| m.map().blocked(m.map().cell_of(Point2::new(x, y)));
    m.advance(2 * S);
    assert!(!blocked(&m, only_first));
    assert!(blocked(&m, both), "the second hold still covers the overlap");
    assert!(blocked(&m, only_second));
    assert_eq!(m.map().next_release_us(), Some(6 * S));
    // Time that goes back releases nothing.
    m.advance(0);
    assert!(blocked(&m, both));
    // `add_blocked` moves time too: the second hold ends before the third begins.
    m.add_blocked(&square(20.0, 0.0, 1.0), 7 * S, u64::MAX).unwrap();
    assert!(!blocked(&m, both) && !blocked(&m, only_second));
    assert!(blocked(&m, (20.25, 0.25)));
    assert_eq!(m.map().next_release_us(), Some(u64::MAX), "the hold's end saturates");
}

#[test]
fn bad_footprints_are_errors_and_touch_nothing() {
    let mut m = mapper();
    m.refresh(Point2::default());
    let mut nan = square(0.0, 0.0, 1.0);
    nan[2].y = f64::NAN;
    let mut inf = square(0.0, 0.0, 1.0);
    inf[0].x = f64::INFINITY;
    let many: Vec<Point2> = (0..=MAX_POLYGON_VERTICES)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / (MAX_POLYGON_VERTICES + 1) as f64;
            Point2::new(a.cos(), a.sin())
        })
        .collect();
    assert_eq!(m.add_blocked(&[], 0, S), Err(MapInputError::TooFewVertices(0)));
    assert_eq!(m.add_blocked(&square(0.0, 0.0, 1.0)[..2], 0, S), Err(MapInputError::TooFewVertices(2)));
    assert_eq!(m.add_blocked(&nan, 0, S), Err(MapInputError::NonFinite));
    assert_eq!(m.add_blocked(&inf, 0, S), Err(MapInputError::NonFinite));
    assert!(matches!(m.add_blocked(&many, 0, S), Err(MapInputError::TooManyVertices { .. })));
    assert!(matches!(m.add_blocked(&square(0.0, 0.0, 400.0), 0, S), Err(MapInputError::TooLarge { .. })));
    assert!(matches!(m.add_blocked(&square(2e7, 0.0, 1.0), 0, S), Err(MapInputError::OutOfBounds(_))));
    assert_eq!(m.map().tile_count(), 0);
    assert_eq!(m.map().next_release_us(), None);
    assert!(m.refresh(Point2::default()).is_none());
    // A degenerate (zero-depth) area is valid but covers no cell centre: nothing is held.
    let flat = ahead_of(0.0, 0.0, 0.3, 3.0, 3.0, 1.0);
    m.add_blocked(&flat, 0, S).unwrap();
    assert_eq!(m.map().next_release_us(), None);
    assert!(m.refresh(Point2::default()).is_none());
}

#[test]
fn blocking_far_from_the_datum_and_across_tiles() {
    let mut m = mapper();
    // Straddles the tile corner at the origin and lies in four tiles.
    let edge = TILE_CELLS as f64 * 0.5;
    m.add_blocked(&square(edge, -edge, 1.0), 0, S).unwrap();
    assert_eq!(m.map().tile_count(), 4);
    assert!(m.map().blocked(m.map().cell_of(Point2::new(edge - 0.25, -edge + 0.25))));
    assert!(m.map().blocked(m.map().cell_of(Point2::new(edge + 0.25, -edge - 0.25))));
    m.add_blocked(&square(-9.0e6, 9.0e6, 2.0), 0, S).unwrap();
    assert_eq!(m.map().state_at(Point2::new(-9.0e6, 9.0e6)), CellState::Occupied);
    m.advance(S);
    assert!(!m.map().blocked(m.map().cell_of(Point2::new(-9.0e6, 9.0e6))));
}
