//! The fleet run's judge: folds what the launcher observes (each vehicle's `glide status`,
//! the cart twin's world panel, the UAV twins' true positions) into the mission's progress, decides when it is over and
//! writes the summary. Pure: observations and their times in, progress out.

use glide_messages::Point2;
use serde::Serialize;
use serde_json::Value;

/// The fleet's vehicles, in the order observations carry them.
pub(crate) const VEHICLES: [&str; 3] = ["ugv", "uav-search", "uav-scout"];

/// One observation of the whole fleet.
#[derive(Debug, Clone, Default)]
pub(crate) struct Observation {
    /// Seconds since the run started.
    pub(crate) t_s: f64,
    /// Each vehicle's `glide status` (`None`: it did not answer).
    pub(crate) status: [Option<Value>; 3],
    /// The cart twin's world panel: the cart's true pose, odometer and the world's judge.
    pub(crate) cart: Option<Value>,
    /// The UAV twins' true positions, ENU metres (uav-search, uav-scout).
    pub(crate) uav_positions: [Option<[f64; 3]>; 2],
    /// Each vehicle process's restarts so far.
    pub(crate) restarts: [u32; 3],
}

/// How the mission stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum Verdict {
    /// Under way.
    Running,
    /// Every victim reached.
    Succeeded,
    /// Out of time.
    TimedOut,
    /// Stopped by the operator.
    Stopped,
}

/// A counter summed over a process's incarnations (it restarts from zero with the process).
#[derive(Debug, Clone, Copy, Default)]
struct Incarnations {
    before: u64,
    last: u64,
}

impl Incarnations {
    fn see(&mut self, value: u64) {
        if value < self.last {
            self.before += self.last;
        }
        self.last = value;
    }

    fn total(&self) -> u64 {
        self.before + self.last
    }
}

/// A victim the ground vehicle was told of, and how far it is from the nearest true one.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Detection {
    /// When the ground vehicle first had it, seconds.
    pub(crate) t_s: f64,
    /// Where the fleet put it, ENU metres.
    pub(crate) at: [f64; 2],
    /// Distance to the nearest true victim, metres.
    pub(crate) error_m: f64,
}

/// A vehicle's link figures at the end.
#[derive(Debug, Clone, Default, Serialize)]
pub(crate) struct LinkFigures {
    /// Messages committed to the outbox.
    pub(crate) sent: u64,
    /// Messages delivered to this vehicle.
    pub(crate) delivered: u64,
    /// Frames sent again.
    pub(crate) resent: u64,
    /// Frames this vehicle rejected, all reasons.
    pub(crate) rejected: u64,
    /// Messages still waiting for an acknowledgement.
    pub(crate) unacknowledged: u64,
}

/// The judge.
#[derive(Debug)]
pub(crate) struct Judge {
    victims: Vec<Point2>,
    timeout_s: f64,
    verdict: Verdict,
    /// Trajectories: ugv (x, y), uav-search and uav-scout (x, y, z), with their times.
    trajectories: [Vec<(f64, [f64; 3])>; 3],
    detections: Vec<Detection>,
    reached_s: Vec<f64>,
    collisions: u64,
    driven_m: f64,
    plans: u64,
    victims_sent: Incarnations,
    obstacles_sent: Incarnations,
    obstacles_received: u64,
    links: [LinkFigures; 3],
    restarts: [u32; 3],
    last: Observation,
}

impl Judge {
    /// A judge of a mission to reach `victims`, over after `timeout_s`.
    pub(crate) fn new(victims: Vec<Point2>, timeout_s: f64) -> Self {
        Self {
            victims,
            timeout_s,
            verdict: Verdict::Running,
            trajectories: Default::default(),
            detections: Vec::new(),
            reached_s: Vec::new(),
            collisions: 0,
            driven_m: 0.0,
            plans: 0,
            victims_sent: Incarnations::default(),
            obstacles_sent: Incarnations::default(),
            obstacles_received: 0,
            links: Default::default(),
            restarts: [0; 3],
            last: Observation::default(),
        }
    }

    /// Take one observation; the verdict after it.
    pub(crate) fn observe(&mut self, o: &Observation) -> Verdict {
        if let Some(world) = &o.cart {
            if let (Some(x), Some(y)) = (world["x"].as_f64(), world["y"].as_f64()) {
                self.trajectories[0].push((o.t_s, [x, y, 0.0]));
            }
            self.driven_m = world["driven_m"].as_f64().unwrap_or(self.driven_m);
            self.collisions = world["collisions"].as_u64().unwrap_or(self.collisions);
            let reached = world["reached"].as_array().map_or(0, Vec::len);
            while self.reached_s.len() < reached {
                self.reached_s.push(o.t_s);
            }
        }
        if let Some(ugv) = &o.status[0] {
            let mission = &ugv["panels"]["mission"];
            self.plans = mission["plans"].as_u64().unwrap_or(self.plans);
            self.obstacles_received = mission["obstacles"].as_u64().unwrap_or(self.obstacles_received);
            for v in mission["victims"].as_array().into_iter().flatten().skip(self.detections.len()) {
                let at = [v["x"].as_f64().unwrap_or(f64::NAN), v["y"].as_f64().unwrap_or(f64::NAN)];
                let p = Point2::new(at[0], at[1]);
                let error_m = self.victims.iter().map(|t| t.distance(p)).fold(f64::INFINITY, f64::min);
                self.detections.push(Detection { t_s: o.t_s, at, error_m });
            }
        }
        for (i, position) in o.uav_positions.iter().enumerate() {
            if let Some(p) = position {
                self.trajectories[i + 1].push((o.t_s, *p));
            }
        }
        if let Some(search) = &o.status[1] {
            self.victims_sent.see(counter(search, "uav-search/geolocation", "victims"));
        }
        if let Some(scout) = &o.status[2] {
            self.obstacles_sent.see(counter(scout, "uav-scout/geolocation", "obstacles"));
        }
        for (i, s) in o.status.iter().enumerate() {
            if let Some(s) = s {
                self.links[i] = link_figures(&s["panels"]["link"]);
            }
        }
        self.restarts = o.restarts;
        self.last = o.clone();
        if self.verdict == Verdict::Running {
            if !self.victims.is_empty() && self.reached_s.len() >= self.victims.len() {
                self.verdict = Verdict::Succeeded;
            } else if o.t_s >= self.timeout_s {
                self.verdict = Verdict::TimedOut;
            }
        }
        self.verdict
    }

    /// The operator stopped the run.
    pub(crate) fn stopped(&mut self) {
        if self.verdict == Verdict::Running {
            self.verdict = Verdict::Stopped;
        }
    }

    /// One line of progress: time, each vehicle's state and position, victims, link.
    pub(crate) fn progress_line(&self) -> String {
        let o = &self.last;
        let at = |i: usize| {
            self.trajectories[i].last().map_or("?".to_string(), |(_, p)| {
                if i == 0 {
                    format!("({:.0}, {:.0})", p[0], p[1])
                } else {
                    format!("({:.0}, {:.0}, {:.0} m)", p[0], p[1], p[2])
                }
            })
        };
        let state = |i: usize| match &o.status[i] {
            Some(s) => s["mode"].as_str().unwrap_or("?").to_string(),
            None => "down".to_string(),
        };
        let peers = |i: usize| {
            o.status[i].as_ref().map_or(0, |s| {
                s["panels"]["link"]["peers"]
                    .as_object()
                    .map_or(0, |p| p.values().filter(|v| v["connected"] == Value::Bool(true)).count())
            })
        };
        let survey = o.status[1]
            .as_ref()
            .and_then(|s| s["panels"]["autopilot"]["mission"]["current"].as_u64())
            .map_or(String::new(), |c| format!(" item {c}"));
        format!(
            "t {:6.1} s | ugv {} {} | uav-search {} {}{survey} | uav-scout {} {} | victims detected {} reached {}/{} | link peers {}/{}/{}",
            o.t_s,
            state(0),
            at(0),
            state(1),
            at(1),
            state(2),
            at(2),
            self.detections.len(),
            self.reached_s.len(),
            self.victims.len(),
            peers(0),
            peers(1),
            peers(2),
        )
    }

    /// The summary at the end.
    pub(crate) fn summary(&self) -> Summary {
        let dist = |i: usize| {
            self.trajectories[i]
                .windows(2)
                .map(|w| {
                    let (a, b) = (w[0].1, w[1].1);
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
                })
                .sum::<f64>()
        };
        Summary {
            verdict: self.verdict,
            duration_s: self.last.t_s,
            victims: self.victims.len(),
            first_detection_s: self.detections.first().map(|d| d.t_s),
            reached_s: self.reached_s.clone(),
            detections: self.detections.clone(),
            max_detection_error_m: self
                .detections
                .iter()
                .map(|d| d.error_m)
                .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e)))),
            ugv_driven_m: self.driven_m,
            search_flown_m: dist(1),
            scout_flown_m: dist(2),
            collisions: self.collisions,
            plans: self.plans,
            victims_sent: self.victims_sent.total(),
            victims_received: self.detections.len() as u64,
            obstacles_sent: self.obstacles_sent.total(),
            obstacles_received: self.obstacles_received,
            links: VEHICLES.iter().map(|v| v.to_string()).zip(self.links.iter().cloned()).collect(),
            restarts: VEHICLES.iter().map(|v| v.to_string()).zip(self.restarts).collect(),
        }
    }

    /// The trajectories (ugv, uav-search, uav-scout): time and ENU position.
    pub(crate) fn trajectories(&self) -> &[Vec<(f64, [f64; 3])>; 3] {
        &self.trajectories
    }
}

/// What a fleet run did.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Summary {
    /// How it ended.
    pub(crate) verdict: Verdict,
    /// How long it ran, seconds.
    pub(crate) duration_s: f64,
    /// True victims in the world.
    pub(crate) victims: usize,
    /// When the ground vehicle first knew of a victim, seconds.
    pub(crate) first_detection_s: Option<f64>,
    /// When each victim was reached, seconds.
    pub(crate) reached_s: Vec<f64>,
    /// Every victim the ground vehicle was told of.
    pub(crate) detections: Vec<Detection>,
    /// The largest of their errors, metres.
    pub(crate) max_detection_error_m: Option<f64>,
    /// The cart's odometer, metres.
    pub(crate) ugv_driven_m: f64,
    /// The search UAV's flown distance (horizontal, sampled), metres.
    pub(crate) search_flown_m: f64,
    /// The scout's flown distance (horizontal, sampled), metres.
    pub(crate) scout_flown_m: f64,
    /// Times the cart touched an obstacle.
    pub(crate) collisions: u64,
    /// Plans the ground vehicle made.
    pub(crate) plans: u64,
    /// Victims the searcher's geolocation reported, over all its incarnations.
    pub(crate) victims_sent: u64,
    /// Victims the ground vehicle received.
    pub(crate) victims_received: u64,
    /// Obstacle reports the scout's geolocation sent, over all its incarnations.
    pub(crate) obstacles_sent: u64,
    /// Obstacle reports the ground vehicle received.
    pub(crate) obstacles_received: u64,
    /// Each vehicle's link figures.
    pub(crate) links: std::collections::BTreeMap<String, LinkFigures>,
    /// Each vehicle process's restarts.
    pub(crate) restarts: std::collections::BTreeMap<String, u32>,
}

/// Counter `name` of the actor at `path` in a status document (0 when absent).
pub(crate) fn counter(status: &Value, path: &str, name: &str) -> u64 {
    status["actors"]
        .as_array()
        .into_iter()
        .flatten()
        .find(|a| a["path"] == path)
        .and_then(|a| a["counters"][name].as_u64())
        .unwrap_or(0)
}

fn link_figures(link: &Value) -> LinkFigures {
    let sum = |v: &Value| v.as_object().map_or(0, |m| m.values().filter_map(Value::as_u64).sum());
    LinkFigures {
        sent: link["sent"].as_u64().unwrap_or(0),
        delivered: link["delivered"].as_u64().unwrap_or(0),
        resent: link["resent"].as_u64().unwrap_or(0),
        rejected: sum(&link["rejected"]),
        unacknowledged: link["outbox"].as_object().map_or(0, |m| m.values().filter_map(|s| s["depth"].as_u64()).sum()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ugv(victims: Value) -> Value {
        json!({
            "mode": "running",
            "actors": [],
            "panels": {
                "mission": { "victims": victims, "plans": 2, "obstacles": 1 },
                "link": { "sent": 5, "delivered": 3, "resent": 1, "rejected": { "duplicate": 2 }, "outbox": {} }
            }
        })
    }

    fn cart(x: f64, reached: usize) -> Value {
        json!({ "x": x, "y": 10.0, "driven_m": x, "collisions": 0, "reached": vec![json!({}); reached] })
    }

    fn search(victims: u64) -> Value {
        json!({ "mode": "running", "actors": [ { "path": "uav-search/geolocation", "counters": { "victims": victims } } ], "panels": {} })
    }

    #[test]
    fn the_mission_succeeds_when_every_victim_is_reached_and_detections_carry_their_error() {
        let mut j = Judge::new(vec![Point2::new(50.0, 50.0)], 100.0);
        let o = |t_s, (x, victims, reached), search_s| Observation {
            t_s,
            status: [Some(ugv(victims)), Some(search_s), None],
            cart: Some(cart(x, reached)),
            ..Default::default()
        };
        let seen = || json!([{ "x": 50.3, "y": 50.4 }]);
        assert_eq!(j.observe(&o(1.0, (0.0, json!([]), 0), search(0))), Verdict::Running);
        assert_eq!(j.observe(&o(2.0, (1.0, seen(), 0), search(1))), Verdict::Running);
        // The searcher restarted: its counter starts again from zero.
        assert_eq!(j.observe(&o(3.0, (2.0, seen(), 0), search(0))), Verdict::Running);
        assert_eq!(j.observe(&o(4.0, (3.0, seen(), 1), search(1))), Verdict::Succeeded);
        let s = j.summary();
        assert_eq!(s.first_detection_s, Some(2.0));
        assert_eq!(s.reached_s, [4.0]);
        assert!((s.max_detection_error_m.unwrap() - 0.5).abs() < 1e-9);
        assert_eq!((s.victims_sent, s.victims_received), (2, 1));
        assert_eq!(s.links["ugv"].rejected, 2);
        assert!(j.progress_line().contains("reached 1/1"), "{}", j.progress_line());
    }

    #[test]
    fn the_mission_times_out_and_a_stop_is_not_a_success() {
        let mut j = Judge::new(vec![Point2::new(50.0, 50.0)], 10.0);
        let o = |t_s| Observation { t_s, ..Default::default() };
        assert_eq!(j.observe(&o(5.0)), Verdict::Running);
        j.stopped();
        assert_eq!(j.observe(&o(11.0)), Verdict::Stopped);
        let mut j = Judge::new(vec![Point2::new(50.0, 50.0)], 10.0);
        assert_eq!(j.observe(&o(11.0)), Verdict::TimedOut);
        assert!(j.progress_line().contains("ugv down"), "{}", j.progress_line());
    }
}
