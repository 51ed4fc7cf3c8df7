//! The lock-step mission: the UGV's role flow ([`glide_roles::ugv::UgvFlow`], the same
//! wiring and cores `glide run` runs as actors) stepped by the lock-step executor
//! ([`glide_roles::lockstep::LockStep`]) around the simulated hardware: the bicycle model
//! behind the drive-by-wire core and the simulated PACMOD, the scout airframe behind the
//! MAVLink bridge and the simulated PX4, the LiDAR window, the scout camera. The vehicle
//! file that ships gives every parameter and rate. The clocks tick at integer microsecond
//! periods: the simulation step (the scout and the link), tracking's and scout tasking's
//! ticks, and drive-by-wire's command rate (the pose and the LiDAR when due, then the
//! drive-by-wire core, the simulated PACMOD and the vehicle model on the flow's latest
//! command); at each instant the executor settles the flow before drive-by-wire runs. Messages between the vehicles
//! go through the fleet link ([`crate::fleet_link`]), framed and decoded on the way. The judge (collision,
//! arrival, no path, immobilisation, time) only observes. A seed fixes a trial to the bit:
//! no wall clock, no unseeded randomness, no iteration over hash maps that matters.

use glide_emergency_brake::ObstaclePoints;
use glide_mapping::{LidarWindow, Mapper};
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::local::PlanStatus;
use glide_params::UgvParams;
use glide_roles::lockstep::LockStep;
use glide_roles::ugv::{Delivery, UgvOutput};
use glide_scout_tasking::node::ScoutTaskingMsg;
use glide_tracking::node::TrackingMsg;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use glide_roles::ugv::SAME_VICTIM_M;

use crate::boundaries::{drivable_within, truly_unreachable};
use crate::drive::DriveChain;
use crate::fleet_link::{FleetHub, FleetLink, Inbox};
use crate::geometry::Aabb;
use crate::record::{FlowSetup, FlowTap, MapPrior, TappedFlow};
use crate::scout_stack::ScoutStack;
use crate::sensors::lidar_window;
use crate::time_use::TimeUse;
use crate::{Setting, SimConfig, TruthGrid, World};

/// A plan that stays `NoPath` this long ends the trial as [`Failure::NoPath`], seconds.
const NO_PATH_LIMIT_S: f64 = 15.0;
/// Below this progress over [`IMMOBILISED_WINDOW_S`] after the recovery core has raised its
/// request, the trial ends as [`Failure::Immobilised`], metres.
const IMMOBILISED_PROGRESS_M: f64 = 1.0;
/// See [`IMMOBILISED_PROGRESS_M`], seconds.
const IMMOBILISED_WINDOW_S: f64 = 30.0;
/// After the last victim is accounted for, the judge watches the vehicle until it is
/// slower than [`STANDSTILL_MPS`], for at most this long, seconds (collisions and leaving
/// the area still count).
const SETTLE_S: f64 = 10.0;
/// See [`SETTLE_S`], m/s.
const STANDSTILL_MPS: f64 = 0.05;
/// The trajectories are sampled this often for pictures, vehicle-model steps.
const TRACK_EVERY: u64 = 8;

/// Why a trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Not every victim reached within the time limit.
    Timeout,
    /// The vehicle's footprint touched an obstacle.
    Collision,
    /// The planner found no path on the map for [`NO_PATH_LIMIT_S`].
    NoPath,
    /// The vehicle made no progress even after the recovery core's request and back-off.
    Immobilised,
    /// The vehicle's footprint left the operating area.
    LeftArea,
    /// The vehicle reported a standoff arrival while a drivable pose within the arrival
    /// radius existed on the true world.
    StoppedShort,
    /// The vehicle gave a victim up as unreachable while a way to it existed.
    FalseUnreachable,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Failure::Timeout => "timeout",
            Failure::Collision => "collision",
            Failure::NoPath => "no path",
            Failure::Immobilised => "immobilised",
            Failure::LeftArea => "left-area",
            Failure::StoppedShort => "stopped-short",
            Failure::FalseUnreachable => "false-unreachable",
        })
    }
}

/// The outcome of one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionResult {
    /// World name.
    pub world: String,
    /// Setting.
    pub setting: Setting,
    /// λ.
    pub lambda: f64,
    /// Seed.
    pub seed: u64,
    /// Every victim reached (or truly unreachable and reported so) within the time limit,
    /// without collision, inside the operating area.
    pub success: bool,
    /// Why not, when not.
    pub failure: Option<Failure>,
    /// Simulated time until the last victim was reached (or the trial ended), seconds.
    pub duration_s: f64,
    /// Distance the ground vehicle drove until the last victim was accounted for (or the
    /// trial ended), metres.
    pub distance_m: f64,
    /// The ground vehicle's speed when the trial ended, m/s (it ends once the vehicle has
    /// come to rest after the last victim, or when it fails).
    pub end_speed_mps: f64,
    /// Plans made after the first.
    pub replans: u32,
    /// Distance the scout flew, metres (0 without a scout).
    pub scout_distance_m: f64,
    /// Victims reached.
    pub victims_reached: usize,
    /// Of those, reached at a standoff (the closest drivable pose, beyond the arrival radius).
    pub standoff_arrivals: usize,
    /// Victims the vehicle gave up as unreachable, truly so.
    pub victims_unreachable: usize,
    /// Victims in the world.
    pub victims_total: usize,
    /// The time limit of this trial, seconds.
    pub time_limit_s: f64,
    /// Recovery requests the ground vehicle sent.
    pub recovery_requests: u32,
    /// Times the emergency brake started braking.
    #[serde(default)]
    pub emergency_brakes: u32,
    /// Drive-by-wire frames sent to PACMOD.
    pub can_frames: u64,
    /// MAVLink setpoints the scout's PX4 received.
    pub scout_setpoints: u64,
    /// Obstacle reports the scout sent.
    pub obstacle_reports: u64,
    /// Camera frames dropped by the attitude gate.
    pub gated_frames: u64,
    /// FNV-1a hash of every ground-vehicle pose and scout position, bit for bit.
    pub trajectory_hash: u64,
    /// Where the time went until the last victim was accounted for (or the trial ended).
    pub time_use: TimeUse,
}

/// What a run keeps besides its result, for pictures and logs.
#[derive(Debug, Clone, Default)]
pub struct MissionTrace {
    /// Where the ground vehicle started (the world's start, jittered).
    pub start: Point2,
    /// The ground vehicle's positions, every few steps.
    pub ugv: Vec<Point2>,
    /// The scout's ground track, every few steps.
    pub scout: Vec<Point2>,
    /// The map as the vehicle knew it at the end over the world's bounds: cell codes,
    /// columns, rows, resolution.
    pub known: (Vec<u8>, usize, usize, f64),
    /// Where the vehicle ended.
    pub end: Point2,
    /// The `candump -L` log, when asked for.
    pub can_log: Option<Vec<u8>>,
}

/// What to keep while running.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunOptions {
    /// Keep trajectories and the final map.
    pub trace: bool,
    /// Keep the CAN log.
    pub can_log: bool,
}

struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn f64(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

/// The start pose of a trial: the world's, moved by up to ± `jitter` m per axis (drawn
/// again, up to 100 times, while the vehicle would start touching an obstacle).
fn jittered_start(world: &World, ugv: &UgvParams, jitter: f64, rng: &mut ChaCha8Rng) -> Pose2 {
    if jitter <= 0.0 {
        return world.start;
    }
    for _ in 0..100 {
        let p = Pose2::new(
            world.start.x + rng.gen_range(-jitter..=jitter),
            world.start.y + rng.gen_range(-jitter..=jitter),
            world.start.heading_rad,
        );
        let model = crate::vehicle::BicycleModel::new(ugv.clone(), p);
        let [w, h] = world.bounds_m;
        if p.x >= 0.0 && p.y >= 0.0 && p.x <= w && p.y <= h && !world.collides(&model.footprint()) {
            return p;
        }
    }
    world.start
}

/// The time limit: `timeout_s`, or `tour_time_factor` x the straight-line tour through the
/// victims (in file order) at full speed, whichever is longer.
pub fn time_limit_s(world: &World, start: Point2, cfg: &SimConfig, ugv: &UgvParams) -> f64 {
    let mut at = start;
    let mut tour = 0.0;
    for v in &world.victims {
        tour += at.distance(*v);
        at = *v;
    }
    cfg.timeout_s.max(cfg.tour_time_factor * tour / ugv.max_speed_mps)
}

/// Run one trial of `world` under `cfg`. `truth` is `TruthGrid::new(world, 0.5)` (shared
/// between trials of the same world).
pub fn run_mission(
    world: &World,
    truth: &TruthGrid,
    cfg: &SimConfig,
    opts: RunOptions,
) -> (MissionResult, MissionTrace) {
    Mission::new(world, truth, cfg, opts, None).run()
}

/// [`run_mission`], showing the UGV's flow to `tap` ([`crate::record`]).
pub fn run_mission_tapped(
    world: &World,
    truth: &TruthGrid,
    cfg: &SimConfig,
    opts: RunOptions,
    tap: Box<dyn FlowTap>,
) -> (MissionResult, MissionTrace) {
    Mission::new(world, truth, cfg, opts, Some(tap)).run()
}

/// What the UGV's flow of a trial of `world` under `cfg` is built from: the vehicle file's
/// cores with the trial's λ (and, for *Local*, the LiDAR's window as the planning window),
/// the scout under *GLIDE*, the world's area, and under *GT* the whole world in the map.
pub fn flow_setup(world: &World, cfg: &SimConfig) -> FlowSetup {
    let file = &cfg.ugv;
    // Local is the paper's "only onboard LiDAR": the LiDAR senses its window, what it
    // has seen stays in the map, and the planner plans on the whole window with the
    // unknown as free, as for GLIDE.
    let mut cores = file.cores.clone();
    cores.planner.lambda = cfg.lambda;
    if cfg.setting == Setting::LocalWindow {
        // The planning window is the LiDAR's own.
        let cells = (cfg.lidar_window_m / cores.mapping.resolution_m).round().max(1.0) as u32;
        cores.mapping.window_width_cells = cells;
        cores.mapping.window_height_cells = cells;
    }
    let mut prior = MapPrior::default();
    if cfg.setting == Setting::Gt {
        let [w, h] = world.bounds_m;
        prior.free.push(Aabb { min: Point2::new(0.0, 0.0), max: Point2::new(w, h) }.corners().to_vec());
        for (i, ring) in world.obstacles.iter().enumerate() {
            if !cfg.unmapped_obstacles.contains(&i) {
                prior.obstacles.push(ring.clone());
            }
        }
    }
    FlowSetup {
        cores,
        me: file.ugv_id(),
        boot_epoch: 1,
        scout: file.scout_id().filter(|_| cfg.setting == Setting::Glide),
        area: Some(world.area.vertices().to_vec()),
        prior,
    }
}

/// The senders outside the flow, ranked after its nodes (the executor's canonical order).
mod source {
    /// The pose source (the vehicle model's state).
    pub(super) const POSE: u32 = 100;
    /// The LiDAR.
    pub(super) const LIDAR: u32 = 101;
    /// The fleet link's inbox.
    pub(super) const FLEET: u32 = 102;
    /// The cores' clocks.
    pub(super) const CLOCK: u32 = 103;
    /// The mission's start (known victims).
    pub(super) const START: u32 = 104;
}

struct Mission<'w> {
    world: &'w World,
    truth: &'w TruthGrid,
    cfg: SimConfig,
    opts: RunOptions,
    rng: ChaCha8Rng,
    step_us: u64,
    limit_s: f64,
    _hub: FleetHub,
    ugv_link: FleetLink,
    inbox: Inbox,
    exec: LockStep<TappedFlow>,
    drive: DriveChain,
    scout: Option<ScoutStack>,
    lidar: LidarWindow,
    remaining: Vec<Point2>,
    /// How many of the flow's arrivals and unreachable reports the judge has checked.
    judged: (usize, usize),
    hash: Fnv,
    trace: MissionTrace,
}

impl<'w> Mission<'w> {
    fn new(
        world: &'w World,
        truth: &'w TruthGrid,
        cfg: &SimConfig,
        opts: RunOptions,
        tap: Option<Box<dyn FlowTap>>,
    ) -> Self {
        let file = &cfg.ugv;
        let ugv = file.cores.ugv.clone();
        let me = file.ugv_id();
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let start = jittered_start(world, &ugv, cfg.start_jitter_m, &mut rng);
        let step_us = (cfg.step_s * 1e6).round() as u64;
        let limit_s = time_limit_s(world, start.position(), cfg, &ugv);
        let hub = FleetHub::new();
        let ugv_link = hub.endpoint(me);
        let inbox = ugv_link.subscribe();
        let setup = flow_setup(world, cfg);
        let flow = setup.build().expect("a loaded world's area is a valid area");
        let scout = setup.scout.map(|id| ScoutStack::new(cfg, id, world, start.position(), &hub, &mut rng));
        let mut exec = LockStep::new(TappedFlow::new(flow, tap));
        if let Some(seed) = cfg.permute_seed {
            exec = exec.permute(seed);
        }
        let drive = DriveChain::new(file.drive_by_wire.clone(), ugv.clone(), start, opts.can_log);
        let lidar =
            LidarWindow::new(GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: 1, height: 1 });
        Self {
            world,
            truth,
            cfg: cfg.clone(),
            opts,
            rng,
            step_us,
            limit_s,
            _hub: hub,
            ugv_link,
            inbox,
            exec,
            drive,
            scout,
            lidar,
            remaining: world.victims.clone(),
            judged: (0, 0),
            hash: Fnv::new(),
            trace: MissionTrace { start: start.position(), ..MissionTrace::default() },
        }
    }

    /// The scout and the link at one of the simulation's steps: the scout flies and looks,
    /// the link delivers what reached the ground vehicle.
    fn scout_step(&mut self, now_us: u64) {
        let dt = self.step_us as f64 * 1e-6;
        if let Some(scout) = &mut self.scout {
            scout.step(now_us, dt, self.world, &mut self.rng);
        }
        while let Some(d) = self.inbox.try_recv() {
            self.exec.inject(source::FLEET, UgvOutput::Fleet(d.message));
        }
    }

    /// The vehicle's own senses at one of the vehicle model's instants: the LiDAR when due,
    /// then the pose. When the whole map is known the window does not feed the map: only its
    /// occupied cells reach the emergency brake.
    fn sense(&mut self, lidar_due: bool) {
        let pose = self.drive.vehicle.centre_pose();
        if lidar_due {
            lidar_window(self.truth, pose.position(), self.cfg.lidar_window_m, &mut self.lidar);
            let out = if self.cfg.setting == Setting::Gt {
                self.lidar.view().map(|view| UgvOutput::LidarPoints(ObstaclePoints::occupied_cells(&view)))
            } else {
                Some(UgvOutput::Lidar(self.lidar.clone()))
            };
            if let Some(out) = out {
                self.exec.inject(source::LIDAR, out);
            }
        }
        self.exec.inject(source::POSE, UgvOutput::Pose { pose, speed_mps: self.drive.vehicle.speed_mps });
    }

    /// Check what the vehicle reported since the last call against the true world: a
    /// standoff arrival counts when no drivable pose within the arrival radius existed (else
    /// [`Failure::StoppedShort`]); a victim given up counts when no way to it existed (else
    /// [`Failure::FalseUnreachable`]). Victims accounted for leave `remaining`.
    fn judge_reports(
        &mut self,
        centre: Point2,
        reached: &mut usize,
        standoffs: &mut usize,
        unreachable: &mut usize,
    ) -> Result<(), Failure> {
        let sinks = &self.exec.flow().sinks;
        let arrivals: Vec<_> = sinks.arrivals[self.judged.0..].to_vec();
        let given_up: Vec<_> = sinks.unreachable[self.judged.1..].to_vec();
        self.judged = (sinks.arrivals.len(), sinks.unreachable.len());
        let ugv = &self.cfg.ugv.cores.ugv;
        let radius = self.cfg.ugv.cores.tracking.arrival_radius_m;
        // The vehicle's margin plus a cell of its map: an obstacle may sit anywhere in the
        // cell it marks.
        let mapping = &self.cfg.ugv.cores.mapping;
        let margin = mapping.localisation_margin_m + mapping.resolution_m;
        // Victims count as reachable when a drivable way comes within the planner's goal
        // search radius of them: the vehicle's declared reach.
        let reach = self.cfg.ugv.cores.planner.goal_search_radius_m;
        let clearance = self.cfg.ugv.cores.mapping.localisation_margin_m;
        // Arrivals within the radius are the judge's own rule's to see.
        for a in arrivals.into_iter().filter(|a| a.standoff_m > radius) {
            let Some(i) = self.remaining.iter().position(|v| v.distance(a.victim) <= SAME_VICTIM_M) else { continue };
            let victim = self.remaining[i];
            if drivable_within(self.world, ugv, margin, victim, radius) {
                return Err(Failure::StoppedShort);
            }
            self.remaining.remove(i);
            *reached += 1;
            *standoffs += 1;
        }
        for target in given_up {
            let Some(i) = self.remaining.iter().position(|v| v.distance(target) <= SAME_VICTIM_M) else { continue };
            if !truly_unreachable(self.world, ugv, clearance, centre, self.remaining[i], reach) {
                return Err(Failure::FalseUnreachable);
            }
            self.remaining.remove(i);
            *unreachable += 1;
        }
        Ok(())
    }

    fn run(mut self) -> (MissionResult, MissionTrace) {
        let period = |hz: f64| ((1e6 / hz).round() as u64).max(1);
        let tracking_us = self.exec.flow().tracking_period_us();
        let tasking_us = self.exec.flow().scout_tasking_period_us();
        let dbw_us = period(self.cfg.ugv.drive_by_wire.command_rate_hz);
        let lidar_us = period(self.cfg.lidar_rate_hz);
        let arrival_radius_m = self.cfg.ugv.cores.tracking.arrival_radius_m;
        let mut next = Clocks { scout: 0, lidar: 0, tracking: 0, tasking: tasking_us.map(|_| 0), dbw: 0 };
        let mut failure = None;
        let mut steps: u64 = 0;
        let mut end_of_time = 0u64;
        let mut no_path_since: Option<u64> = None;
        let mut reached = 0usize;
        let (mut standoffs, mut unreachable) = (0usize, 0usize);
        let mut finished_us = None;
        let mut finished_odometer_m = None;
        let mut time_use = TimeUse::default();
        let mut progress_mark: Option<(u64, Point2)> = None;
        let limit_us = (self.limit_s * 1e6) as u64;
        self.exec.inject(source::START, UgvOutput::KnownVictims(self.world.victims.clone()));
        loop {
            let now_us = next.earliest();
            self.exec.advance(now_us);
            self.exec.flow_mut().at(now_us);
            if now_us == next.scout {
                self.scout_step(now_us);
                next.scout += self.step_us;
            }
            // The pose source reports the vehicle model's state at its instants.
            if now_us == next.dbw {
                let lidar_due = now_us >= next.lidar;
                if lidar_due {
                    next.lidar += lidar_us * ((now_us - next.lidar) / lidar_us + 1);
                }
                self.sense(lidar_due);
            }
            if now_us == next.tracking {
                self.exec.deliver(source::CLOCK, Delivery::Tracking(TrackingMsg::Tick));
                next.tracking += tracking_us;
            }
            if let (Some(t), Some(p)) = (next.tasking.as_mut(), tasking_us) {
                if now_us == *t {
                    self.exec.deliver(source::CLOCK, Delivery::ScoutTasking(ScoutTaskingMsg::Tick));
                    *t += p;
                }
            }
            if let Err(e) = self.exec.settle() {
                panic!("the UGV's flow must settle: {e}");
            }
            for msg in std::mem::take(&mut self.exec.flow_mut().sinks.outbox) {
                let _ = self.ugv_link.send(msg);
            }
            // The judge watches the plan: a NoPath that outlasts the recovery core's bounded
            // back-offs ends the trial.
            let flow = self.exec.flow();
            match flow.sinks.plan.as_ref().map(|p| p.status) {
                Some(PlanStatus::NoPath) if !flow.recovery.recovering() => {
                    let since = *no_path_since.get_or_insert(now_us);
                    if now_us - since > (NO_PATH_LIMIT_S * 1e6) as u64 {
                        failure = Some(Failure::NoPath);
                        break;
                    }
                }
                _ => no_path_since = None,
            }
            if now_us != next.dbw {
                continue;
            }
            // Drive-by-wire, PACMOD and the vehicle model, one command period, on the latest
            // arbitrated command.
            let command = self.exec.flow().sinks.command;
            self.drive.step(now_us, dbw_us as f64 * 1e-6, command, true);
            if finished_us.is_none() {
                let flow = self.exec.flow();
                time_use.add(
                    dbw_us as f64 * 1e-6,
                    flow.recovery.recovering(),
                    flow.sinks.plan.as_ref().map(|p| p.status),
                    self.drive.vehicle.speed_mps,
                    flow.tracking_speed_limit(),
                );
            }
            next.dbw += dbw_us;
            steps += 1;
            let now_us = next.dbw;
            end_of_time = now_us;
            let v = &self.drive.vehicle;
            self.hash.f64(v.pose.x);
            self.hash.f64(v.pose.y);
            self.hash.f64(v.pose.heading_rad);
            if let Some(s) = &self.scout {
                self.hash.f64(s.model.position[0]);
                self.hash.f64(s.model.position[1]);
            }
            if self.opts.trace && steps.is_multiple_of(TRACK_EVERY) {
                self.trace.ugv.push(v.pose.position());
                if let Some(s) = &self.scout {
                    self.trace.scout.push(s.ground());
                }
            }
            // The judge: collision, the area, arrival, the vehicle's own reports checked on
            // the true world, immobilisation, time. It only observes.
            let footprint = v.footprint();
            if self.world.collides(&footprint) {
                failure = Some(Failure::Collision);
                break;
            }
            if !self.world.inside_area(&footprint) {
                failure = Some(Failure::LeftArea);
                break;
            }
            if let Some(done_us) = finished_us {
                // Every victim is accounted for: watch the vehicle come to rest.
                if v.speed_mps.abs() < STANDSTILL_MPS || now_us - done_us >= (SETTLE_S * 1e6) as u64 {
                    break;
                }
                continue;
            }
            let centre = v.centre();
            let before = self.remaining.len();
            self.remaining.retain(|p| p.distance(centre) > arrival_radius_m);
            reached += before - self.remaining.len();
            if let Err(f) = self.judge_reports(centre, &mut reached, &mut standoffs, &mut unreachable) {
                failure = Some(f);
                break;
            }
            if self.remaining.is_empty() {
                finished_us = Some(now_us);
                finished_odometer_m = Some(self.drive.vehicle.odometer_m);
                continue;
            }
            if self.exec.flow().sinks.recovery_requests > 0 {
                let mark = *progress_mark.get_or_insert((now_us, centre));
                if centre.distance(mark.1) >= IMMOBILISED_PROGRESS_M {
                    progress_mark = Some((now_us, centre));
                } else if now_us - mark.0 > (IMMOBILISED_WINDOW_S * 1e6) as u64 {
                    failure = Some(Failure::Immobilised);
                    break;
                }
            }
            if now_us >= limit_us {
                failure = Some(Failure::Timeout);
                break;
            }
        }
        let end_us = finished_us.unwrap_or(end_of_time);
        let success = failure.is_none() && self.remaining.is_empty();
        let (scout_distance_m, scout_setpoints, obstacle_reports, gated) = self
            .scout
            .as_ref()
            .map_or((0.0, 0, 0, 0), |s| (s.model.odometer_m, s.setpoints_received(), s.camera.reports, s.camera.gated));
        let sinks = &self.exec.flow().sinks;
        let result = MissionResult {
            world: self.world.name.clone(),
            setting: self.cfg.setting,
            lambda: self.cfg.lambda,
            seed: self.cfg.seed,
            success,
            failure,
            duration_s: end_us as f64 * 1e-6,
            distance_m: finished_odometer_m.unwrap_or(self.drive.vehicle.odometer_m),
            end_speed_mps: self.drive.vehicle.speed_mps,
            replans: sinks.plans.saturating_sub(1),
            scout_distance_m,
            victims_reached: reached,
            standoff_arrivals: standoffs,
            victims_unreachable: unreachable,
            victims_total: self.world.victims.len(),
            time_limit_s: self.limit_s,
            recovery_requests: sinks.recovery_requests,
            emergency_brakes: sinks.emergency_brakes.len() as u32,
            can_frames: self.drive.frames_sent,
            scout_setpoints,
            obstacle_reports,
            gated_frames: gated,
            trajectory_hash: self.hash.0,
            time_use,
        };
        if self.opts.trace {
            self.trace.end = self.drive.vehicle.pose.position();
            self.trace.ugv.push(self.trace.end);
            self.trace.known = known_map(self.exec.flow().mapping.mapper(), self.world);
        }
        self.trace.can_log = self.drive.take_log();
        (result, self.trace)
    }
}

/// The next instant of each of the mission's clocks, microseconds.
struct Clocks {
    scout: u64,
    lidar: u64,
    tracking: u64,
    tasking: Option<u64>,
    dbw: u64,
}

impl Clocks {
    /// The earliest instant something is due (the pose and the LiDAR ride on the vehicle
    /// model's instants).
    fn earliest(&self) -> u64 {
        self.scout.min(self.tracking).min(self.dbw).min(self.tasking.unwrap_or(u64::MAX))
    }
}

/// The mission map over the world's bounds, undilated, as cell codes.
fn known_map(mapper: &Mapper, world: &World) -> (Vec<u8>, usize, usize, f64) {
    let map = mapper.map();
    let res = map.resolution_m();
    let (w, h) = ((world.bounds_m[0] / res).ceil() as usize, (world.bounds_m[1] / res).ceil() as usize);
    let mut cells = vec![CellState::Unknown as u8; w * h];
    for y in 0..h {
        for x in 0..w {
            cells[y * w + x] = map.state((x as i32, y as i32)) as u8;
        }
    }
    (cells, w, h, res)
}
