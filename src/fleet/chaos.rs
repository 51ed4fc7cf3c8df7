//! Faults on demand (`glide fleet --chaos`), each once, when the mission is where the fault
//! hurts most:
//!
//! - while the searcher's geolocation holds a candidate victim (it is seeing one), its
//!   detector's process is killed with SIGKILL, and the link between the searcher and the
//!   ground vehicle is cut for [`CUT`];
//! - once the ground vehicle has been driving for [`SCOUT_KILL_AFTER`] on its plan, the
//!   scout's whole process is killed with SIGKILL (the launcher starts it again).

use std::time::Duration;

use serde::Serialize;

use crate::fleet::judge::Observation;
use crate::fleet::processes::Kept;
use crate::fleet::proxy::Proxy;
use crate::fleet::resources;

/// How long the searcher–ground vehicle link is cut.
pub(crate) const CUT: Duration = Duration::from_secs(10);
/// How long after the ground vehicle's first plan the scout is killed.
pub(crate) const SCOUT_KILL_AFTER: Duration = Duration::from_secs(10);

/// A fault injected.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Fault {
    /// When, seconds into the run.
    pub(crate) t_s: f64,
    /// What.
    pub(crate) what: String,
}

/// The fault schedule.
#[derive(Debug, Default)]
pub(crate) struct Chaos {
    on: bool,
    detector_killed: bool,
    link_cut: bool,
    first_plan_s: Option<f64>,
    scout_killed: bool,
    faults: Vec<Fault>,
}

impl Chaos {
    /// A schedule that injects faults only when `on`.
    pub(crate) fn new(on: bool) -> Self {
        Self { on, ..Self::default() }
    }

    /// The faults injected so far.
    pub(crate) fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Inject what is due after observation `o`. `kept` are the vehicle processes (ugv,
    /// uav-search, uav-scout), `cut` the two fault proxies between the searcher and the
    /// ground vehicle.
    pub(crate) fn step(&mut self, o: &Observation, kept: &[Kept], cut: &[Proxy; 2]) {
        if !self.on {
            return;
        }
        let sees_a_victim =
            o.status[1].as_ref().and_then(|s| s["panels"]["geolocation"]["candidates"].as_u64()).is_some_and(|c| c > 0);
        if sees_a_victim && !self.detector_killed {
            let detector = kept[1].state().pid.and_then(|pid| {
                resources::children(pid).into_iter().find(|c| resources::cmdline(*c).contains("__isolated-child"))
            });
            if let Some(pid) = detector {
                // SAFETY: kill(2) on a child of a process this launcher keeps.
                unsafe { libc::kill(pid as libc::pid_t, libc::SIGKILL) };
                self.detector_killed = true;
                self.record(o.t_s, format!("SIGKILL of the searcher's detector process {pid} while it sees a victim"));
            }
        }
        if sees_a_victim && !self.link_cut {
            self.link_cut = true;
            for p in cut {
                let p = p.clone();
                tokio::spawn(async move { p.cut_for(CUT).await });
            }
            self.record(o.t_s, format!("the link between uav-search and ugv cut for {} s", CUT.as_secs()));
        }
        let plans = o.status[0].as_ref().and_then(|s| s["panels"]["mission"]["plans"].as_u64()).unwrap_or(0);
        if plans > 0 && self.first_plan_s.is_none() {
            self.first_plan_s = Some(o.t_s);
        }
        let due = self.first_plan_s.is_some_and(|t| o.t_s - t >= SCOUT_KILL_AFTER.as_secs_f64());
        if due && !self.scout_killed && kept[2].signal(libc::SIGKILL) {
            self.scout_killed = true;
            self.record(o.t_s, "kill -9 of the uav-scout process".into());
        }
    }

    fn record(&mut self, t_s: f64, what: String) {
        tracing::warn!(t_s, "fault: {what}");
        self.faults.push(Fault { t_s, what });
    }
}
