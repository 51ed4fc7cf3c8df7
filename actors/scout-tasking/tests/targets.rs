//! The scout target on a straight plan, a curved plan and past the plan's end; the rate.

use glide_messages::grid::{GridGeometry, GridView};
use glide_messages::local::{Plan, PlanStatus};
use glide_messages::{Point2, Pose2, VehicleId};
use glide_scout_tasking::{extension_target, AdaptiveLeadConfig, ScoutInputs, ScoutTasker, ScoutTaskingConfig};

fn plan(points: impl IntoIterator<Item = (f64, f64)>, status: PlanStatus) -> Plan {
    let poses: Vec<Pose2> = points.into_iter().map(|(x, y)| Pose2::new(x, y, 0.0)).collect();
    Plan {
        seq: 1,
        stamp_us: 0,
        target: poses.last().unwrap().position(),
        goal: poses.last().unwrap().position(),
        status,
        poses,
    }
}

fn inputs<'a>(vehicle: Pose2, plan: Option<&'a Plan>, beyond: Option<Point2>) -> ScoutInputs<'a> {
    ScoutInputs { vehicle, speed_mps: 2.0, plan, beyond, grid: None }
}

fn tasker() -> ScoutTasker {
    ScoutTasker::new(ScoutTaskingConfig::default(), VehicleId(1), 7, VehicleId(3))
}

fn close(a: Point2, b: Point2, tol: f64) -> bool {
    a.distance(b) <= tol
}

#[test]
fn straight_plan_leads_by_fifteen_metres_from_the_projection() {
    let p = plan((0..=100).map(|k| (k as f64 * 0.5, 0.0)), PlanStatus::ReachesGoal);
    // The vehicle 1 m off the path at x = 5: projection at arc 5, target at arc 20.
    let t = tasker().target(&inputs(Pose2::new(5.0, 1.0, 0.0), Some(&p), None)).unwrap();
    assert!(close(t, Point2::new(20.0, 0.0), 1e-9), "{t:?}");
}

#[test]
fn curved_plan_measures_along_the_arc_not_the_chord() {
    // A quarter circle of radius 20 m from (0, 0) heading east, turning left, 0.5 m steps.
    let r = 20.0;
    let steps = (r * std::f64::consts::FRAC_PI_2 / 0.5).ceil() as usize;
    let p = plan(
        (0..=steps).map(|k| {
            let th = (k as f64 * 0.5 / r).min(std::f64::consts::FRAC_PI_2);
            (r * th.sin(), r * (1.0 - th.cos()))
        }),
        PlanStatus::ReachesGoal,
    );
    let t = tasker().target(&inputs(Pose2::new(0.0, 0.0, 0.0), Some(&p), None)).unwrap();
    let th = 15.0 / r;
    let on_arc = Point2::new(r * th.sin(), r * (1.0 - th.cos()));
    // Polyline vs arc: chords of 0.5 m on a 20 m radius differ by millimetres.
    assert!(close(t, on_arc, 0.01), "{t:?} vs {on_arc:?}");
    // The straight-line distance is shorter than the lead: it really followed the curve.
    assert!(t.distance(Point2::new(0.0, 0.0)) < 14.8);
}

#[test]
fn past_the_plan_end_it_heads_for_the_next_victim_and_stops_there() {
    let p = plan([(0.0, 0.0), (5.0, 0.0), (10.0, 0.0)], PlanStatus::ReachesGoal);
    let next = Point2::new(10.0, 30.0);
    // At arc 2: 8 m of plan left, 7 m on toward the next victim.
    let t = tasker().target(&inputs(Pose2::new(2.0, 0.0, 0.0), Some(&p), Some(next))).unwrap();
    assert!(close(t, Point2::new(10.0, 7.0), 1e-9), "{t:?}");
    // Near the end with the next victim 5 m past it: the target stops at that victim.
    let near = Point2::new(13.0, 4.0);
    let t = tasker().target(&inputs(Pose2::new(9.0, 0.0, 0.0), Some(&p), Some(near))).unwrap();
    assert_eq!(t, near);
    // No next victim: the plan's end.
    let t = tasker().target(&inputs(Pose2::new(9.0, 0.0, 0.0), Some(&p), None)).unwrap();
    assert_eq!(t, Point2::new(10.0, 0.0));
}

#[test]
fn the_extension_goes_to_the_victim_behind_a_proxy_goal() {
    let first = Some(Point2::new(100.0, 0.0));
    let second = Some(Point2::new(0.0, 100.0));
    let proxy = plan([(0.0, 0.0), (70.0, 0.0)], PlanStatus::ReachesProxyGoal);
    let reaches = plan([(0.0, 0.0), (100.0, 0.0)], PlanStatus::ReachesGoal);
    assert_eq!(extension_target(Some(&proxy), first, second), first);
    assert_eq!(extension_target(Some(&reaches), first, second), second);
    assert_eq!(extension_target(Some(&reaches), first, None), first);
    assert_eq!(extension_target(None, first, second), first);
}

#[test]
fn tasks_come_at_the_configured_rate_with_consecutive_numbers() {
    let p = plan([(0.0, 0.0), (50.0, 0.0)], PlanStatus::ReachesGoal);
    let cfg = ScoutTaskingConfig { rate_hz: 2.0, ..Default::default() };
    let mut t = ScoutTasker::new(cfg, VehicleId(1), 7, VehicleId(3));
    let i = inputs(Pose2::new(0.0, 0.0, 0.0), Some(&p), None);
    let sent: Vec<(f64, u64)> = (0..=40)
        .filter_map(|k| {
            let now = 100.0 + k as f64 * 0.1;
            t.due(now, &i).map(|task| (now, task.meta.seq))
        })
        .collect();
    // 4 s at 2 Hz: t = 100.0, 100.5, ..., 104.0.
    assert_eq!(sent.len(), 9, "{sent:?}");
    assert!(sent.windows(2).all(|w| w[1].1 == w[0].1 + 1 && (w[1].0 - w[0].0 - 0.5).abs() < 1e-6));
    let task = ScoutTasker::new(ScoutTaskingConfig::default(), VehicleId(1), 7, VehicleId(3)).due(2.5, &i).unwrap();
    assert_eq!(
        (task.scout, task.meta.source, task.meta.boot_epoch, task.meta.stamp_us),
        (VehicleId(3), VehicleId(1), 7, 2_500_000)
    );
    assert_eq!((task.altitude_m, task.lead_offset_m), (15.0, 15.0));
    assert!(t.due(f64::NAN, &i).is_none());
    // Nothing to look at: nothing sent, and the slot is not used up.
    let mut idle = tasker();
    assert!(idle.due(0.0, &inputs(Pose2::default(), None, None)).is_none());
    assert!(idle.due(0.1, &i).is_some());
}

#[test]
fn adaptive_lead_grows_with_speed_and_with_what_is_already_known() {
    let p = plan((0..=200).map(|k| (k as f64 * 0.5, 0.0)), PlanStatus::ReachesGoal);
    let g = GridGeometry { origin: Point2::new(-10.0, -10.0), resolution_m: 0.5, width: 240, height: 40 };
    let unknown = vec![0u8; g.len()];
    let known = vec![1u8; g.len()];
    let cfg = ScoutTaskingConfig {
        adaptive: AdaptiveLeadConfig { enabled: true, ..Default::default() },
        ..Default::default()
    };
    let a = cfg.adaptive.clone();
    let t = ScoutTasker::new(cfg, VehicleId(1), 0, VehicleId(2));
    let at = |speed: f64, cells: &[u8]| {
        let i = ScoutInputs {
            vehicle: Pose2::new(0.0, 0.0, 0.0),
            speed_mps: speed,
            plan: Some(&p),
            beyond: None,
            grid: Some(GridView::new(g, cells).unwrap()),
        };
        t.lead_offset_m(&i)
    };
    assert!((at(0.0, &unknown) - 15.0).abs() < 1e-9);
    assert!((at(1.0, &unknown) - (15.0 + a.speed_gain_s)).abs() < 1e-9);
    assert!((at(0.0, &known) - (15.0 + a.known_gain_m)).abs() < 1e-9);
    assert_eq!(at(2.0, &known), a.max_m, "clamped");
    assert!((at(f64::NAN, &unknown) - 15.0).abs() < 1e-9);
    // The fixed default ignores speed.
    assert_eq!(tasker().lead_offset_m(&inputs(Pose2::default(), Some(&p), None)), 15.0);
}
