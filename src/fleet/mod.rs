//! `glide fleet --simulate --world FILE`: the whole fleet on one host. The launcher runs
//! the simulated world's hardware (the two simulated PX4s and rendered cameras, see
//! [`twins`]; the cart and its PACMOD, see [`cart`]), starts the three vehicles as separate
//! `glide run` processes that reach it over MAVLink/UDP, iceoryx2, CAN over UDP and the
//! sensors' own UDP formats, and each other over the Zenoh link on loopback, keeps them
//! running as systemd would, judges the mission and writes its summary.

pub(crate) mod cart;
pub(crate) mod chaos;
pub(crate) mod judge;
pub(crate) mod plan;
pub(crate) mod processes;
pub(crate) mod proxy;
pub(crate) mod resources;
pub(crate) mod twins;

use std::io::{IsTerminal, Write};
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glide_messages::Point2;
use glide_runtime::control::{self, Request};
use glide_sim::World;
use serde::Serialize;
use tokio::signal::unix::{signal, SignalKind};

use crate::config::VehicleConfig;
use judge::{Judge, Observation, Verdict};
use plan::{FleetOptions, Ports};

/// How often the launcher looks at the fleet.
const OBSERVE_PERIOD: Duration = Duration::from_millis(500);
/// How long one vehicle's status may take to answer.
const STATUS_TIMEOUT: Duration = Duration::from_secs(2);
/// Plain progress lines (not a terminal) come this often.
const PLAIN_LINE_PERIOD: Duration = Duration::from_secs(5);

/// Why a fleet run could not start.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FleetError {
    /// The world file.
    #[error("world: {0}")]
    World(#[from] glide_sim::WorldError),
    /// A vehicle's config with the run's settings.
    #[error("{0}")]
    Config(#[from] glide_runtime::config::ConfigError),
    /// The run directory, a port, a process.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Another launcher runs in the run directory.
    #[error("a fleet is already running in {} (launcher pid {pid}; `glide fleet stop --out {}` ends it)", dir.display(), dir.display())]
    Busy {
        /// The run directory.
        dir: std::path::PathBuf,
        /// The other launcher.
        pid: u32,
    },
    /// No loopback port for a vehicle.
    #[error("{0}")]
    Port(#[from] glide_runtime::ports::NoFreePort),
    /// A vehicle's twin.
    #[error("twin: {0}")]
    Twin(#[from] twins::TwinError),
    /// The shipped fleet file.
    #[error("{}: {source}", path.display())]
    FleetFile {
        /// The file.
        path: PathBuf,
        /// Why it could not be read.
        source: toml::de::Error,
    },
    /// A twin's tree did not start.
    #[error("twin: {0}")]
    Start(String),
}

/// What the run writes at the end (`<run dir>/summary.json`).
#[derive(Serialize)]
struct Report<'a> {
    world: String,
    chaos: bool,
    #[serde(flatten)]
    summary: judge::Summary,
    faults: &'a [chaos::Fault],
    /// How each vehicle stood after the operator's hold, before its process was stopped.
    held: std::collections::BTreeMap<String, String>,
    /// CPU seconds and peak memory of the launcher and each vehicle process tree.
    resources: std::collections::BTreeMap<String, resources::Use>,
    /// Each vehicle's flight recordings of this run (`glide replay` replays the ground
    /// vehicle's first), with their size.
    recordings: std::collections::BTreeMap<String, Recorded>,
    machine: String,
    date: String,
}

/// Make `dir` ready for a new mission: refused while another launcher runs in it; the
/// outboxes and journals of a previous run (`state/`) are removed, so that its victims and
/// obstacle reports are not delivered again into this one.
fn fresh_run_dir(dir: &std::path::Path) -> Result<(), FleetError> {
    let pid_file = dir.join("fleet.pid");
    if let Some(pid) = std::fs::read_to_string(&pid_file).ok().and_then(|s| s.trim().parse::<u32>().ok()) {
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let is_launcher = cmdline.split(|b| *b == 0).any(|arg| arg == b"fleet");
        if pid != std::process::id() && is_launcher {
            return Err(FleetError::Busy { dir: dir.to_path_buf(), pid });
        }
    }
    let state = dir.join("state");
    if state.exists() {
        tracing::info!(dir = %state.display(), "a new mission: removing the previous run's outboxes and journals");
        std::fs::remove_dir_all(&state)?;
    }
    Ok(())
}

/// Run the fleet mission; `Ok(true)` when every victim was reached.
pub(crate) async fn run(opts: FleetOptions, chaos_on: bool, timeout_s: f64) -> Result<bool, FleetError> {
    let world = World::load(&opts.world)?;
    fresh_run_dir(&opts.run_dir)?;
    let launched = std::time::SystemTime::now();
    std::fs::create_dir_all(opts.run_dir.join("rt"))?;
    std::fs::write(opts.run_dir.join("fleet.pid"), std::process::id().to_string())?;
    // The vehicles bind these once started: ports no `bind(0)` meanwhile can be handed.
    let port = glide_runtime::ports::free_loopback_port;
    let proxies = [TcpListener::bind("127.0.0.1:0")?, TcpListener::bind("127.0.0.1:0")?];
    let ports = Ports {
        link: [port()?, port()?, port()?],
        proxy: [proxies[0].local_addr()?.port(), proxies[1].local_addr()?.port()],
        mavlink: [port()?, port()?],
        can: [port()?, port()?],
        senses: [port()?, port()?],
    };
    let shipped = opts.config_dir.join(plan::FLEET_FILE);
    let fleet = plan::fleet_file(&std::fs::read_to_string(&shipped)?, &world)
        .map_err(|source| FleetError::FleetFile { path: shipped, source })?;
    std::fs::write(opts.run_dir.join(plan::FLEET_FILE), fleet)?;
    let plans = plan::plan(&opts, &world, ports);
    let configs: Vec<VehicleConfig> =
        plans.iter().map(|p| VehicleConfig::load_with(&p.config, &p.settings)).collect::<Result<_, _>>()?;

    let sockets: Vec<PathBuf> = configs
        .iter()
        .map(|c| control::socket_path(Some(&opts.run_dir.join("rt")), &c.fleet.name, &c.vehicle.name))
        .collect();
    // The hardware first, as the vehicles are powered before their companions boot.
    let gnss = opts.gnss_sigma_m;
    let cart = cart::build(&configs[0], ports.cart(), sockets[0].clone())?;
    cart.tree.start().await.map_err(|e| FleetError::Start(format!("ugv: {e}")))?;
    let twins = vec![twins::build(&plans[1], &configs[1], gnss)?, twins::build(&plans[2], &configs[2], gnss)?];
    for t in &twins {
        t.tree.start().await.map_err(|e| FleetError::Start(format!("{}: {e}", t.name)))?;
    }
    // The fault hooks: the searcher's way to the ground vehicle and back.
    let loopback = |port: u16| SocketAddr::from(([127, 0, 0, 1], port));
    let [p0, p1] = proxies;
    let cut = [proxy::Proxy::start(p0, loopback(ports.link[0]))?, proxy::Proxy::start(p1, loopback(ports.link[1]))?];

    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut kept = Vec::new();
    let mut tasks = Vec::new();
    for p in &plans {
        let (k, task) = processes::keep(p, &opts.run_dir, stop_rx.clone())?;
        kept.push(k);
        tasks.push(task);
    }
    tracing::info!(world = %world.name, run_dir = %opts.run_dir.display(), "fleet running");
    println!("fleet on {}: logs and results in {}", world.name, opts.run_dir.display());

    let mut judge = Judge::new(world.victims.clone(), timeout_s);
    let mut chaos = chaos::Chaos::new(chaos_on);
    let mut sampler = resources::Sampler::default();
    let (mut sigterm, mut sigint) = (signal(SignalKind::terminate())?, signal(SignalKind::interrupt())?);
    let tty = std::io::stdout().is_terminal();
    let started = Instant::now();
    let mut next_line = started;
    let mut every = tokio::time::interval(OBSERVE_PERIOD);
    let verdict = loop {
        tokio::select! {
            _ = every.tick() => {}
            _ = sigterm.recv() => { judge.stopped(); break Verdict::Stopped; }
            _ = sigint.recv() => { judge.stopped(); break Verdict::Stopped; }
        }
        let observation = observe(started, &sockets, (&cart, &twins), &kept).await;
        let verdict = judge.observe(&observation);
        sampler.sample("launcher", Some(std::process::id()));
        for k in &kept {
            sampler.sample(&k.name, k.state().pid);
        }
        chaos.step(&observation, &kept, &cut);
        let line = judge.progress_line();
        if tty {
            print!("\r\x1b[2K{line}");
            let _ = std::io::stdout().flush();
        } else if Instant::now() >= next_line {
            next_line += PLAIN_LINE_PERIOD;
            println!("{line}");
        }
        if verdict != Verdict::Running {
            break verdict;
        }
    };
    if tty {
        println!();
    }
    tracing::info!(?verdict, "fleet mission over; holding, then stopping the vehicles");
    let held = hold(&sockets, &cart, &twins).await;
    stop_tx.send_replace(true);
    for t in tasks {
        let _ = t.await;
    }
    for t in &twins {
        let _ = t.tree.shutdown().await;
    }
    let _ = cart.tree.shutdown().await;
    let report = Report {
        world: world.name.clone(),
        chaos: chaos_on,
        summary: judge.summary(),
        faults: chaos.faults(),
        held,
        resources: sampler.totals(),
        recordings: plans
            .iter()
            .map(|p| (p.name.clone(), Recorded::since(&opts.run_dir, &p.name, launched, started.elapsed())))
            .collect(),
        machine: machine(),
        date: date(),
    };
    let json = serde_json::to_string_pretty(&report).unwrap_or_default();
    std::fs::write(opts.run_dir.join("summary.json"), format!("{json}\n"))?;
    print_summary(&report, &kept);
    write_picture(&opts.run_dir, &world, &judge, &report.summary);
    let _ = std::fs::remove_file(opts.run_dir.join("fleet.pid"));
    Ok(verdict == Verdict::Succeeded)
}

/// How long the launcher waits for the fleet to hold before it stops the processes anyway.
const HOLD_TIMEOUT: Duration = Duration::from_secs(15);

/// The operator's hold on every vehicle (`glide hold`): the cart brakes and holds, the UAVs
/// hold position. Waits until each vehicle reports its safe state, the cart's PACMOD brakes
/// and each simulated PX4 flies AUTO.LOITER (or [`HOLD_TIMEOUT`]); says how each stood.
async fn hold(
    sockets: &[PathBuf],
    cart: &cart::CartTwin,
    twins: &[twins::Twin],
) -> std::collections::BTreeMap<String, String> {
    let asked = sockets.to_vec();
    let answers = tokio::task::spawn_blocking(move || {
        asked.iter().map(|s| control::request(s, &Request::Hold, STATUS_TIMEOUT)).collect::<Vec<_>>()
    })
    .await
    .unwrap_or_default();
    for (name, a) in judge::VEHICLES.iter().zip(&answers) {
        match a {
            Ok(r) if r.ok => tracing::info!(vehicle = name, "holding"),
            Ok(r) => tracing::warn!(vehicle = name, why = ?r.error, "hold refused"),
            Err(e) => tracing::warn!(vehicle = name, error = %e, "hold not delivered"),
        }
    }
    let end = Instant::now() + HOLD_TIMEOUT;
    loop {
        let asked = sockets.to_vec();
        let modes = tokio::task::spawn_blocking(move || {
            asked
                .iter()
                .map(|s| {
                    control::request(s, &Request::Status, STATUS_TIMEOUT)
                        .ok()
                        .and_then(|r| r.status)
                        .map_or("no answer".to_string(), |st| st.mode)
                })
                .collect::<Vec<_>>()
        })
        .await
        .unwrap_or_default();
        let px4: Vec<String> = twins
            .iter()
            .map(|t| {
                t.tree
                    .panels()
                    .snapshot()
                    .get(glide_sim_live::px4::PANEL)
                    .and_then(|p| p["mode"].as_str().map(String::from))
                    .unwrap_or_default()
            })
            .collect();
        let brake = cart.world_panel().and_then(|p| p["brake"].as_f64()).unwrap_or(0.0);
        let all = modes.iter().all(|m| m == "safe_state") && px4.iter().all(|m| m == "Loiter") && brake > 0.0;
        if all || Instant::now() >= end {
            let mut held = std::collections::BTreeMap::new();
            for (i, name) in judge::VEHICLES.iter().enumerate() {
                let mut how = modes.get(i).cloned().unwrap_or_default();
                if i == 0 {
                    how = format!("{how}, PACMOD brake {brake:.2}");
                } else {
                    how = format!("{how}, PX4 {}", px4.get(i - 1).map_or("?", String::as_str));
                }
                held.insert(name.to_string(), how);
            }
            return held;
        }
        tokio::time::sleep(OBSERVE_PERIOD).await;
    }
}

/// Look at every vehicle and twin once.
async fn observe(
    started: Instant,
    sockets: &[PathBuf],
    (cart, twins): (&cart::CartTwin, &[twins::Twin]),
    kept: &[processes::Kept],
) -> Observation {
    let sockets = sockets.to_vec();
    let status = tokio::task::spawn_blocking(move || {
        sockets.iter().map(|s| control::request(s, &Request::Status, STATUS_TIMEOUT).ok()).collect::<Vec<_>>()
    })
    .await
    .unwrap_or_default();
    let mut o = Observation { t_s: started.elapsed().as_secs_f64(), ..Default::default() };
    for (i, r) in status.into_iter().enumerate().take(3) {
        o.status[i] = r.filter(|r| r.ok).and_then(|r| serde_json::to_value(r.status?).ok());
    }
    o.cart = cart.world_panel();
    for (i, t) in twins.iter().enumerate().take(2) {
        o.uav_positions[i] = t.pose().map(|p| p.position_enu_m);
    }
    for (i, k) in kept.iter().enumerate().take(3) {
        o.restarts[i] = k.state().restarts;
    }
    o
}

fn print_summary(r: &Report<'_>, kept: &[processes::Kept]) {
    let s = &r.summary;
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    println!("mission: {:?} after {:.1} s on {}", s.verdict, s.duration_s, r.world);
    println!(
        "  first detection at {} s; victims reached {}/{} at {:?} s",
        opt(s.first_detection_s),
        s.reached_s.len(),
        s.victims,
        s.reached_s.iter().map(|t| (t * 10.0).round() / 10.0).collect::<Vec<_>>()
    );
    for d in &s.detections {
        println!("  victim at ({:.2}, {:.2}): {:.2} m from the truth", d.at[0], d.at[1], d.error_m);
    }
    println!(
        "  ugv drove {:.1} m ({} plans, {} collisions); search flew {:.0} m, scout {:.0} m",
        s.ugv_driven_m, s.plans, s.collisions, s.search_flown_m, s.scout_flown_m
    );
    println!(
        "  detections sent {} / received {}; obstacle reports sent {} / received {}",
        s.victims_sent, s.victims_received, s.obstacles_sent, s.obstacles_received
    );
    for (v, l) in &s.links {
        println!(
            "  link {v}: sent {} delivered {} resent {} rejected {} unacknowledged {}",
            l.sent, l.delivered, l.resent, l.rejected, l.unacknowledged
        );
    }
    for k in kept {
        let st = k.state();
        println!("  {}: restarts {} {:?}, stopped: {}", k.name, st.restarts, st.exits, st.stopped.unwrap_or_default());
    }
    for (v, how) in &r.held {
        println!("  held before stopping: {v}: {how}");
    }
    for f in r.faults {
        println!("  fault at {:.1} s: {}", f.t_s, f.what);
    }
    for (name, u) in &r.resources {
        println!("  {name}: {:.1} CPU s, peak {:.0} MiB", u.cpu_s, u.max_rss_mib);
    }
    for (name, r) in &r.recordings {
        let files: Vec<String> = r.files.iter().map(|f| f.display().to_string()).collect();
        let files = if files.is_empty() { "nothing".to_owned() } else { files.join(", ") };
        println!("  {name} recorded {:.1} MB/min: {files}", r.bytes_per_minute / 1e6);
    }
}

/// A vehicle's flight recordings of one run.
#[derive(Serialize)]
struct Recorded {
    /// Its `.mcap` files, oldest first.
    files: Vec<PathBuf>,
    /// Their bytes.
    bytes: u64,
    /// Bytes per minute of the mission.
    bytes_per_minute: f64,
}

impl Recorded {
    /// The `.mcap` files of `vehicle` in `run_dir` written since `since`, over a mission of
    /// `mission`.
    fn since(run_dir: &Path, vehicle: &str, since: std::time::SystemTime, mission: Duration) -> Self {
        let dir = run_dir.join("recordings").join(vehicle);
        let mut files: Vec<(PathBuf, u64)> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let m = e.metadata().ok()?;
                let new = m.modified().is_ok_and(|t| t >= since);
                let mcap = e.path().extension().is_some_and(|x| x == "mcap");
                (new && mcap).then(|| (e.path(), m.len()))
            })
            .collect();
        files.sort();
        let bytes = files.iter().map(|f| f.1).sum();
        let minutes = mission.as_secs_f64().max(1.0) / 60.0;
        Self { files: files.into_iter().map(|f| f.0).collect(), bytes, bytes_per_minute: bytes as f64 / minutes }
    }
}

/// The picture of the run: the world, the three trajectories and the detections, as SVG
/// and PNG in the run directory.
fn write_picture(run_dir: &Path, world: &World, judge: &Judge, summary: &judge::Summary) {
    let track =
        |i: usize| -> Vec<Point2> { judge.trajectories()[i].iter().map(|(_, p)| Point2::new(p[0], p[1])).collect() };
    let (ugv, search, scout) = (track(0), track(1), track(2));
    let detections: Vec<Point2> = summary.detections.iter().map(|d| Point2::new(d.at[0], d.at[1])).collect();
    let title = format!(
        "{} | glide fleet | {:?} after {:.0} s | ugv {:.0} m",
        world.name, summary.verdict, summary.duration_s, summary.ugv_driven_m
    );
    let pic =
        glide_sim::svg::FleetPicture { title, ugv: &ugv, scout: &scout, search: &search, detections: &detections };
    let svg = glide_sim::svg::render_fleet(world, &pic);
    match crate::cli::figures::write_svg_and_png(run_dir, "fleet", &svg) {
        Ok([svg, png]) => println!("picture: {}, {}", svg.display(), png.display()),
        Err(e) => tracing::warn!(error = %e, "cannot write the picture"),
    }
}

/// Where the run's sockets, outboxes, logs and results go by default.
pub(crate) fn default_run_dir() -> PathBuf {
    PathBuf::from("out/fleet")
}

/// The machine, for result files.
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    format!("{cpu}, {} cores", std::thread::available_parallelism().map_or(0, |n| n.get()))
}

/// Now, UTC, for result files.
fn date() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_run_removes_the_last_runs_state_and_refuses_a_running_launcher() {
        let dir = tempfile::tempdir().unwrap();
        let outbox = dir.path().join("state").join("uav-search");
        std::fs::create_dir_all(&outbox).unwrap();
        std::fs::write(outbox.join("outbox.redb"), b"a victim of the last mission").unwrap();
        // A stale pid file: that process is gone (or is not a launcher).
        std::fs::write(dir.path().join("fleet.pid"), "1").unwrap();
        fresh_run_dir(dir.path()).unwrap();
        assert!(!dir.path().join("state").exists());

        // A launcher still running there: refused, nothing removed.
        std::fs::create_dir_all(&outbox).unwrap();
        let mut other = std::process::Command::new("sh").args(["-c", "sleep 30; true", "fleet"]).spawn().unwrap();
        std::fs::write(dir.path().join("fleet.pid"), other.id().to_string()).unwrap();
        // Until its exec, the child's command line is this test's.
        let end = std::time::Instant::now() + Duration::from_secs(10);
        while !std::fs::read_to_string(format!("/proc/{}/cmdline", other.id())).unwrap_or_default().contains("fleet") {
            assert!(std::time::Instant::now() < end, "the child did not start");
            std::thread::yield_now();
        }
        let refused = fresh_run_dir(dir.path());
        other.kill().unwrap();
        other.wait().unwrap();
        let e = refused.unwrap_err();
        assert!(matches!(e, FleetError::Busy { pid, .. } if pid == other.id()), "{e}");
        assert!(e.to_string().contains("glide fleet stop"), "{e}");
        assert!(outbox.exists());
    }
}
