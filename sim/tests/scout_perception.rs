//! The scout's perception in the lock-step simulation: the detector model's boxes go through
//! the vehicle's geolocation core, and what reaches the fleet link covers the true obstacles
//! (ideal: exactly what the camera sees; field: within the estimator's errors).

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::wire::WireMessage;
use glide_messages::VehicleId;
use glide_sim::fleet_link::FleetHub;
use glide_sim::geometry::{self, rectangle, signed_area2, Aabb};
use glide_sim::scout_stack::ScoutStack;
use glide_sim::{PerceptionMode, SimConfig, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const AT: Point2 = Point2::new(100.0, 100.0);

fn world() -> World {
    let obstacles = vec![
        // Axis-aligned, west of the scout.
        rectangle(Point2::new(85.0, 100.0), 12.0, 2.0, 0.0),
        // A 1 m wall at 45° through the footprint's north-east quarter.
        rectangle(Point2::new(110.0, 110.0), 20.0, 1.0, 45f64.to_radians()),
    ];
    World {
        name: "scout".into(),
        bounds_m: [200.0, 200.0],
        start: Pose2::new(10.0, 10.0, 0.0),
        victims: vec![Point2::new(190.0, 190.0)],
        obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
        area: glide_sim::world::bounds_area([200.0, 200.0]),
        obstacles,
    }
}

/// What the scout hovering over `AT` sends in `seconds`: obstacle footprints and observed
/// footprints.
fn hover(perception: PerceptionMode, seconds: f64) -> (Vec<Vec<Point2>>, Vec<Vec<Point2>>) {
    let cfg = SimConfig { perception, ..SimConfig::default() };
    let w = world();
    let hub = FleetHub::new();
    let mut inbox = hub.endpoint(VehicleId(1)).subscribe();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut scout = ScoutStack::new(&cfg, VehicleId(3), &w, AT, &hub, &mut rng);
    let dt_us = 20_000;
    for k in 0..(seconds * 1e6 / dt_us as f64) as u64 {
        scout.step(k * dt_us, dt_us as f64 * 1e-6, &w, &mut rng);
    }
    let (mut obstacles, mut observed) = (Vec::new(), Vec::new());
    while let Some(r) = inbox.try_recv() {
        match r.message {
            WireMessage::ObstacleReport(o) => obstacles.push(o.footprint),
            WireMessage::ObservedArea(a) => observed.push(a.footprint),
            _ => {}
        }
    }
    assert!(scout.camera.frames > 0 && scout.camera.boxes > 0, "{:?}", scout.camera);
    (obstacles, observed)
}

/// Points inside each obstacle ring (at least 5 cm from its edges), on a 0.25 m lattice of
/// its bounding box.
fn obstacle_points(w: &World) -> Vec<Point2> {
    let mut pts = Vec::new();
    for ring in &w.obstacles {
        let b = Aabb::of(ring);
        let (nx, ny) = (((b.max.x - b.min.x) / 0.25) as i32, ((b.max.y - b.min.y) / 0.25) as i32);
        for i in 0..=nx {
            for j in 0..=ny {
                let p = Point2::new(b.min.x + 0.125 + f64::from(i) * 0.25, b.min.y + 0.125 + f64::from(j) * 0.25);
                if geometry::contains(ring, p) && geometry::boundary_distance(ring, p) > 0.05 {
                    pts.push(p);
                }
            }
        }
    }
    pts
}

fn distance_to_obstacles(w: &World, p: Point2) -> f64 {
    w.obstacles.iter().map(|r| geometry::region_distance(r, p)).fold(f64::INFINITY, f64::min)
}

#[test]
fn ideal_reports_cover_every_obstacle_point_in_view_and_stay_beside_them() {
    let (obstacles, observed) = hover(PerceptionMode::Ideal, 3.0);
    let w = world();
    assert!(!observed.is_empty());
    for view in &observed {
        let area = signed_area2(view) / 2.0;
        assert!((area - 2500.0).abs() < 25.0, "the level 50 m footprint: {area} m²");
        assert!(view.iter().all(|p| (p.x - AT.x).abs() < 25.5 && (p.y - AT.y).abs() < 25.5), "{view:?}");
    }
    for p in obstacle_points(&w) {
        assert!(obstacles.iter().any(|o| geometry::contains(o, p)), "{p:?} not reported");
    }
    for o in &obstacles {
        for v in o {
            let d = distance_to_obstacles(&w, *v);
            assert!(d < 1.5, "a reported corner {d:.2} m from any obstacle: {v:?}");
        }
    }
}

#[test]
fn field_reports_see_the_centre_and_stay_within_the_estimators_errors() {
    let (obstacles, observed) = hover(PerceptionMode::Field, 10.0);
    let w = world();
    assert!(!observed.is_empty());
    for view in &observed {
        let area = signed_area2(view) / 2.0;
        assert!((area - 2025.0).abs() < 250.0, "the central 90 % of the footprint: {area} m²");
    }
    assert!(!obstacles.is_empty());
    // GPS error (0.5 m σ, wandering), 1° of attitude error at up to 25 m off nadir, 2 px of
    // box noise: corners stay within 4 m.
    let worst = obstacles.iter().flatten().map(|v| distance_to_obstacles(&w, *v)).fold(0.0, f64::max);
    assert!(worst < 4.0, "worst corner {worst:.2} m from any obstacle");
    // Boxes are missed now and then, but over 20 frames every obstacle point is reported.
    let covered =
        obstacle_points(&w).into_iter().filter(|p| obstacles.iter().any(|o| geometry::contains(o, *p))).count();
    let total = obstacle_points(&w).len();
    assert!(covered as f64 > 0.95 * total as f64, "{covered} of {total} obstacle points reported");
}
