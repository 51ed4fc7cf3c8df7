//! The planning window against the mission map: dilation, change boxes, scrolling,
//! evidence sources.

mod support;

use glide_mapping::evidence::Source;
use glide_mapping::{LidarWindow, Mapper, MappingConfig, PlanningWindow};
use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{ObservedArea, ObstacleClass, ObstacleReport};
use glide_params::UgvParams;
use proptest::prelude::*;
use support::{meta, square};

fn report(poly: Vec<Point2>) -> ObstacleReport {
    ObstacleReport { meta: meta(), footprint: poly, class: ObstacleClass::Wall, confidence: 1.0 }
}

fn area(poly: Vec<Point2>) -> ObservedArea {
    ObservedArea { meta: meta(), footprint: poly }
}

fn mapper() -> Mapper {
    Mapper::new(MappingConfig::default(), &UgvParams::default())
}

#[test]
fn window_is_centred_and_obstacles_are_dilated() {
    let mut m = mapper();
    let first = m.refresh(Point2::new(0.1, 0.1)).expect("the first refresh draws the window");
    assert_eq!(first.changed.x1 - first.changed.x0, 300);
    let g = m.view().geometry;
    assert_eq!((g.width, g.height), (300, 300));
    assert!((g.origin.x + 75.0).abs() < 1e-9 && (g.origin.y + 75.0).abs() < 1e-9);

    // A 0.2 m post at (10.25, 0.25): one map cell. Dilation radius 0.75 + 0.5 = 1.25 m: the
    // disc holds every cell whose centre lies within 1.25 m + half a cell = 1.5 m.
    m.add_obstacle_report(&report(square(10.25, 0.25, 0.1))).unwrap();
    let change = m.refresh(Point2::new(0.1, 0.1)).expect("a new obstacle changes the window");
    assert!(change.new_obstacles);
    let v = m.view();
    assert_eq!(v.state_at(Point2::new(10.25, 0.25)), CellState::Occupied);
    assert_eq!(v.state_at(Point2::new(11.75, 0.25)), CellState::Occupied, "1.5 m away: inside the dilation");
    assert_eq!(v.state_at(Point2::new(10.25, 1.75)), CellState::Occupied);
    assert_eq!(v.state_at(Point2::new(11.25, 1.25)), CellState::Occupied, "1.41 m diagonal: inside");
    assert_eq!(v.state_at(Point2::new(12.25, 0.25)), CellState::Unknown, "2 m away: outside");
    assert_eq!(v.state_at(Point2::new(11.75, 0.75)), CellState::Unknown, "1.58 m diagonal: outside");
    // The change box holds every cell that changed.
    let (cx, cy) = v.geometry.cell_of(Point2::new(10.25, 0.25)).unwrap();
    for dx in -4i32..=4 {
        for dy in -4i32..=4 {
            let (x, y) = ((cx as i32 + dx) as u32, (cy as i32 + dy) as u32);
            if v.state(x, y) == CellState::Occupied {
                assert!(change.changed.contains(x, y), "({x}, {y}) changed outside {:?}", change.changed);
            }
        }
    }
    assert!(m.refresh(Point2::new(0.1, 0.1)).is_none(), "nothing new, no notice");
}

#[test]
fn free_footprint_reports_no_new_obstacles() {
    let mut m = mapper();
    m.refresh(Point2::default());
    m.add_observed_area(&area(square(0.0, 0.0, 25.0))).unwrap();
    let c = m.refresh(Point2::default()).unwrap();
    assert!(!c.new_obstacles);
    assert_eq!(m.view().state_at(Point2::new(20.0, -20.0)), CellState::Free);
    assert_eq!(m.view().state_at(Point2::new(30.0, 0.0)), CellState::Unknown);
}

#[test]
fn aerial_free_never_clears_lidar_occupied() {
    let mut m = mapper();
    let g = GridGeometry { origin: Point2::new(-5.0, -5.0), resolution_m: 0.5, width: 20, height: 20 };
    let mut scan = LidarWindow::new(g);
    for x in 0..20 {
        for y in 0..20 {
            scan.set(x, y, CellState::Free);
        }
    }
    scan.set(16, 10, CellState::Occupied); // centre (3.25, 0.25)
    m.add_lidar(&scan).unwrap();
    let p = Point2::new(3.25, 0.25);
    assert!(m.map().lidar_occupied(m.map().cell_of(p)));
    for _ in 0..30 {
        m.add_observed_area(&area(square(0.0, 0.0, 25.0))).unwrap();
    }
    m.refresh(Point2::default());
    assert_eq!(m.map().state_at(p), CellState::Occupied);
    assert_eq!(m.view().state_at(p), CellState::Occupied);
    // An aerially reported obstacle, by contrast, is released by repeated aerial free. Over
    // the free belief of the frames before, aerial hits add up: one report is not enough.
    let q = Point2::new(-10.25, 0.25);
    m.add_obstacle_report(&report(square(q.x, q.y, 0.1))).unwrap();
    assert_ne!(m.map().state_at(q), CellState::Occupied);
    for _ in 0..2 {
        m.add_obstacle_report(&report(square(q.x, q.y, 0.1))).unwrap();
    }
    assert_eq!(m.map().state_at(q), CellState::Occupied);
    for _ in 0..4 {
        m.add_observed_area(&area(square(0.0, 0.0, 25.0))).unwrap();
    }
    assert_eq!(m.map().state_at(q), CellState::Free);
    // LiDAR seeing the cell empty does clear it.
    let mut clear = LidarWindow::new(g);
    clear.set(16, 10, CellState::Free);
    for _ in 0..4 {
        m.add_lidar(&clear).unwrap();
    }
    assert_eq!(m.map().state_at(p), CellState::Free);
}

#[test]
fn window_keeps_what_scrolled_out() {
    let mut m = mapper();
    m.refresh(Point2::default());
    m.add_obstacle_report(&report(square(-20.0, 5.0, 2.0))).unwrap();
    m.refresh(Point2::default());
    assert_eq!(m.view().state_at(Point2::new(-20.0, 5.0)), CellState::Occupied);
    // Drive 200 m east: the obstacle leaves the window.
    let far = Point2::new(200.0, 0.0);
    let c = m.refresh(far).expect("re-centring redraws the window");
    assert!(!c.new_obstacles, "scrolling reveals no new evidence");
    assert!(m.view().geometry.cell_of(Point2::new(-20.0, 5.0)).is_none());
    // Come back: it is still there.
    m.refresh(Point2::default());
    assert_eq!(m.view().state_at(Point2::new(-20.0, 5.0)), CellState::Occupied);
    assert!(m.map().tile_count() >= 1);
}

#[test]
fn small_local_window_follows_the_vehicle() {
    let cfg = MappingConfig {
        window_width_cells: 20,
        window_height_cells: 20,
        recenter_threshold_cells: 0,
        ..Default::default()
    };
    let mut m = Mapper::new(cfg, &UgvParams::default());
    m.add_obstacle_report(&report(square(3.0, 0.0, 0.5))).unwrap();
    m.refresh(Point2::default());
    let g = m.view().geometry;
    assert_eq!((g.width, g.height, g.origin.x, g.origin.y), (20, 20, -5.0, -5.0));
    assert_eq!(m.view().state_at(Point2::new(3.0, 0.0)), CellState::Occupied);
    m.refresh(Point2::new(10.0, 0.0));
    assert_eq!(m.view().geometry.origin.x, 5.0);
    assert_eq!(m.view().state_at(Point2::new(3.0, 0.0)), CellState::Unknown, "outside the window");
}

#[test]
fn malformed_inputs_are_rejected_without_touching_the_map() {
    let mut m = mapper();
    assert!(m.add_obstacle_report(&report(vec![Point2::new(0.0, 0.0)])).is_err());
    assert!(m.add_observed_area(&area(vec![Point2::new(f64::NAN, 0.0); 4])).is_err());
    let g = GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: 4, height: 4 };
    assert!(m.add_lidar(&LidarWindow { geometry: g, cells: vec![2; 3] }).is_err());
    assert_eq!(m.map().tile_count(), 0);
}

/// One random input to the map.
#[derive(Debug, Clone)]
enum Input {
    Obstacle(f64, f64, f64),
    Free(f64, f64, f64),
    Lidar(f64, f64, bool),
    Blocked(f64, f64, f64, u64),
    Advance(u64),
    Move(f64, f64),
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        (-30.0..30.0f64, -30.0..30.0f64, 0.1..4.0f64).prop_map(|(x, y, h)| Input::Obstacle(x, y, h)),
        (-30.0..30.0f64, -30.0..30.0f64, 1.0..25.0f64).prop_map(|(x, y, h)| Input::Free(x, y, h)),
        (-30.0..30.0f64, -30.0..30.0f64, any::<bool>()).prop_map(|(x, y, o)| Input::Lidar(x, y, o)),
        (-30.0..30.0f64, -30.0..30.0f64, 0.1..3.0f64, 0..5_000_000u64)
            .prop_map(|(x, y, h, hold)| Input::Blocked(x, y, h, hold)),
        (0..2_000_000u64).prop_map(Input::Advance),
        (-8.0..8.0f64, -8.0..8.0f64).prop_map(|(x, y)| Input::Move(x, y)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Incremental redraws give exactly what a window built from scratch gives.
    #[test]
    fn incremental_window_equals_full_rebuild(inputs in proptest::collection::vec(input(), 1..24)) {
        let cfg = MappingConfig { window_width_cells: 60, window_height_cells: 50, ..Default::default() };
        let ugv = UgvParams::default();
        let mut m = Mapper::new(cfg.clone(), &ugv);
        let mut ego = Point2::default();
        let mut now = 0u64;
        m.refresh(ego);
        for i in inputs {
            match i {
                Input::Obstacle(x, y, h) => m.add_obstacle_report(&report(square(x, y, h))).unwrap(),
                Input::Free(x, y, h) => m.add_observed_area(&area(square(x, y, h))).unwrap(),
                Input::Lidar(x, y, o) => {
                    let c = m.map().cell_of(Point2::new(x, y));
                    m.map_mut().observe(c, o, Source::Lidar);
                }
                Input::Blocked(x, y, h, hold) => m.add_blocked(&square(x, y, h), now, hold).unwrap(),
                Input::Advance(dt) => {
                    now += dt;
                    m.advance(now);
                }
                Input::Move(dx, dy) => ego = Point2::new(ego.x + dx, ego.y + dy),
            }
            m.refresh(ego);
            let mut fresh_map = m.map().clone();
            let mut fresh = PlanningWindow::new(&cfg, cfg.inflation_radius_m(&ugv));
            // Place the fresh window exactly where the incremental one is.
            let o = m.window().origin_cell().unwrap();
            let centre = fresh_map.center_of((o.0 + 30, o.1 + 25));
            fresh.refresh(&mut fresh_map, centre);
            prop_assert_eq!(fresh.origin_cell(), m.window().origin_cell());
            prop_assert!(fresh.cells() == m.window().cells());
        }
    }
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0..100.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(1e300),
        1 => Just(-2.0e9),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any polygon, LiDAR origin or pose: rejected with an error or absorbed, never a panic.
    #[test]
    fn wild_inputs_never_panic(
        polys in proptest::collection::vec(proptest::collection::vec((wild(), wild()), 0..6), 1..6),
        origin in (wild(), wild()),
        ego in (wild(), wild()),
    ) {
        let cfg = MappingConfig { window_width_cells: 40, window_height_cells: 40, ..Default::default() };
        let mut m = Mapper::new(cfg, &UgvParams::default());
        for p in polys {
            let pts: Vec<Point2> = p.into_iter().map(|(x, y)| Point2::new(x, y)).collect();
            let _ = m.add_obstacle_report(&report(pts.clone()));
            let _ = m.add_blocked(&pts, 0, 1_000_000);
            let _ = m.add_observed_area(&area(pts));
        }
        m.advance(u64::MAX);
        let g = GridGeometry { origin: Point2::new(origin.0, origin.1), resolution_m: 0.5, width: 8, height: 8 };
        let mut scan = LidarWindow::new(g);
        scan.set(3, 3, CellState::Occupied);
        let _ = m.add_lidar(&scan);
        let c = m.map().cell_of(Point2::new(origin.0, origin.1));
        m.map_mut().observe(c, true, Source::Lidar);
        m.refresh(Point2::new(ego.0, ego.1));
        m.refresh(Point2::default());
        prop_assert_eq!(m.view().cells.len(), 1600);
    }
}

#[test]
fn outside_the_operating_area_reads_occupied_and_the_window_covers_the_area() {
    use glide_messages::Area;
    let cfg = MappingConfig { window_width_cells: 100, window_height_cells: 100, ..MappingConfig::default() };
    let mut m = Mapper::new(cfg, &UgvParams::default());
    // An L: 0..40 x 0..40 without its north-east quarter; it fits the 50 m window.
    let ell = vec![
        Point2::new(0.0, 0.0),
        Point2::new(40.0, 0.0),
        Point2::new(40.0, 20.0),
        Point2::new(20.0, 20.0),
        Point2::new(20.0, 40.0),
        Point2::new(0.0, 40.0),
    ];
    m.set_area(Some(Area::new(ell).unwrap()));
    m.refresh(Point2::new(5.0, 5.0)).expect("drawn");
    assert!(m.window().encloses_area(), "{:?}", m.view().geometry);
    let v = m.view();
    assert_eq!(v.state_at(Point2::new(10.0, 10.0)), CellState::Unknown, "inside, unobserved");
    assert_eq!(v.state_at(Point2::new(30.0, 30.0)), CellState::Occupied, "the notch");
    assert_eq!(v.state_at(Point2::new(-1.0, 10.0)), CellState::Occupied, "beyond the west edge");
    // The edge is dilated like an obstacle: the vehicle's centre keeps its half-width and
    // margin (1.25 m) from it.
    assert_eq!(v.state_at(Point2::new(1.0, 10.0)), CellState::Occupied);
    assert_eq!(v.state_at(Point2::new(2.0, 10.0)), CellState::Unknown);
    // Driving across the area does not move the window: it already covers all of it.
    let origin = v.geometry.origin;
    m.refresh(Point2::new(35.0, 5.0));
    assert_eq!(m.view().geometry.origin, origin);

    // An area larger than the window: it follows the vehicle but stays within the area.
    let cfg = MappingConfig { window_width_cells: 40, window_height_cells: 40, ..MappingConfig::default() };
    let mut m = Mapper::new(cfg, &UgvParams::default());
    m.set_area(Some(Area::rectangle(Point2::new(0.0, 0.0), Point2::new(100.0, 100.0)).unwrap()));
    m.refresh(Point2::new(2.0, 50.0)).expect("drawn");
    assert!(!m.window().encloses_area());
    let g = m.view().geometry;
    assert!((g.origin.x - 0.0).abs() < 1e-9 && (g.origin.y - 40.0).abs() < 1e-9, "{g:?}");
}
