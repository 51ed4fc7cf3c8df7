//! The settings' trajectories on one world, as the paper's figure shows them: GT, Local and
//! GLIDE from the same start, in three colours over the true obstacles, a cross where a run
//! failed.

use glide_messages::geometry::Point2;

use crate::mission::{run_mission, MissionResult, MissionTrace, RunOptions};
use crate::svg::Canvas;
use crate::{Setting, SimConfig, TruthGrid, World};

/// The colour a setting's trajectory is drawn in.
pub fn colour(setting: Setting) -> &'static str {
    match setting {
        Setting::Gt => "#2c7fb8",
        Setting::Local => "#e6550d",
        Setting::Glide => "#31a354",
        Setting::LocalWindow => "#756bb1",
    }
}

/// One setting's run on the world, traced.
#[derive(Debug, Clone)]
pub struct TrackRun {
    /// Its result.
    pub result: MissionResult,
    /// Its trajectory and final map.
    pub trace: MissionTrace,
}

/// Run `world` once per setting under `cfg` (its seed, λ, perception and start jitter; the
/// setting replaced), keeping the trajectories: the same seed gives every setting the same
/// start.
pub fn run_settings(world: &World, cfg: &SimConfig, settings: &[Setting]) -> Vec<TrackRun> {
    let truth = TruthGrid::new(world, 0.5);
    settings
        .iter()
        .map(|&setting| {
            let cfg = SimConfig { setting, ..cfg.clone() };
            let (result, trace) = run_mission(world, &truth, &cfg, RunOptions { trace: true, can_log: false });
            TrackRun { result, trace }
        })
        .collect()
}

/// The picture as an SVG document: one `polyline` per run, the legend naming each run's
/// outcome, distance and duration.
pub fn render(world: &World, title: &str, runs: &[TrackRun]) -> String {
    let canvas = Canvas::new(world);
    let mut s = String::with_capacity(32 * 1024);
    canvas.open(&mut s, title);
    canvas.obstacles(&mut s, world);
    for run in runs {
        let points: Vec<Point2> = std::iter::once(run.trace.start).chain(run.trace.ugv.iter().copied()).collect();
        canvas.track(&mut s, &points, colour(run.result.setting), 2.5, "none");
        if run.result.failure.is_some() {
            canvas.cross(&mut s, run.trace.end, colour(run.result.setting));
        }
    }
    let start = runs.first().map_or(world.start.position(), |r| r.trace.start);
    canvas.markers(&mut s, start, &world.victims);
    let labels: Vec<(&str, String)> = runs
        .iter()
        .map(|r| {
            let what = match r.result.failure {
                None => format!("{:.0} m, {:.0} s", r.result.distance_m, r.result.duration_s),
                Some(f) => format!("{f} at {:.0} s", r.result.duration_s),
            };
            (colour(r.result.setting), format!("{}: {what}", r.result.setting.title()))
        })
        .collect();
    let mut legend: Vec<(&str, &str)> = labels.iter().map(|(c, l)| (*c, l.as_str())).collect();
    legend.push(("#333", "obstacles"));
    canvas.close(&mut s, &legend, 190.0);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{rectangle, Aabb};
    use glide_messages::geometry::Pose2;

    #[test]
    fn three_settings_three_trajectories_from_one_start() {
        let obstacles = vec![rectangle(Point2::new(30.0, 30.0), 20.0, 1.5, 0.0)];
        let world = World {
            name: "wall".into(),
            bounds_m: [60.0, 60.0],
            start: Pose2::new(30.0, 50.0, -std::f64::consts::FRAC_PI_2),
            victims: vec![Point2::new(30.0, 12.0)],
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            area: crate::world::bounds_area([60.0, 60.0]),
            obstacles,
        };
        let cfg = SimConfig { seed: 3, start_jitter_m: 2.0, ..SimConfig::default() };
        let runs = run_settings(&world, &cfg, &[Setting::Gt, Setting::Local, Setting::Glide]);
        assert_eq!(runs.len(), 3);
        assert!(runs.iter().all(|r| r.trace.start == runs[0].trace.start), "one start for all");
        assert_ne!(runs[0].trace.start, world.start.position(), "jittered");
        assert!(runs[0].result.success, "{:?}", runs[0].result);
        let svg = render(&world, "wall", &runs);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 3);
        for s in [Setting::Gt, Setting::Local, Setting::Glide] {
            assert!(svg.contains(&format!(r#"stroke="{}""#, colour(s))), "{s:?} drawn");
        }
        assert!(svg.contains("GT Map: ") && svg.contains("GLIDE: "), "the legend names the runs");
    }
}
