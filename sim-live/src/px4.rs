//! The `px4-sim` child of a UAV under `--simulate`: the autopilot crate's simulated PX4
//! (`glide_autopilot::sim::SimPx4`, MAVLink at the byte level) on a UDP socket, flying the
//! simulator's multirotor model (`glide_sim::scout::ScoutModel`, leaning into its
//! acceleration) toward where PX4 flies (the offboard setpoint, or the current mission
//! item in AUTO.MISSION), in real time. The bridge talks to it exactly as to PX4 SITL: the configured
//! `udpin:HOST:PORT` is where this twin sends from an ephemeral port.

use std::net::{Ipv4Addr, SocketAddr};
use std::time::{Duration, Instant};

use glide_autopilot::clock::monotonic_us;
use glide_autopilot::sim::{GnssNoise, SimBatteryConfig, SimPose, SimPx4, SimPx4Config};
use glide_runtime::supervisor::{ChildSpec, PanelBoard, RestartType, StartError};
use glide_sim::camera::TruePose;
use glide_sim::scout::{ScoutLimits, ScoutModel};
use nalgebra::Vector3;

use crate::camera::AirframeTap;
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::net::UdpSocket;
use tokio::task::JoinHandle;

/// The child's name (`uav-scout/px4-sim`).
pub const CHILD_NAME: &str = "px4-sim";

/// Telemetry and model steps per second.
const RATE_HZ: f64 = 50.0;
/// How often the panel [`PANEL`] is refreshed.
const PANEL_PERIOD: Duration = Duration::from_millis(200);
/// The simulated PX4's panel: where the airframe truly is and what PX4 is doing.
pub const PANEL: &str = "px4-sim";

/// The panel's document.
#[derive(serde::Serialize)]
struct Px4Panel {
    /// `Position`, `Offboard`, `Mission`, `Loiter`.
    mode: String,
    armed: bool,
    position_enu_m: [f64; 3],
    mission_current: u16,
}

/// The bridge's address from an `udpin:HOST:PORT` connection (0.0.0.0 reads as loopback).
fn bridge_addr(connection: &str) -> Result<SocketAddr, String> {
    let rest = connection
        .strip_prefix("udpin:")
        .ok_or_else(|| format!("--simulate needs an udpin: autopilot connection, not `{connection}`"))?;
    let (host, port) = rest.rsplit_once(':').ok_or_else(|| format!("no port in `{connection}`"))?;
    let port: u16 = port.parse().map_err(|_| format!("bad port in `{connection}`"))?;
    let ip = match host {
        "0.0.0.0" | "" => Ipv4Addr::LOCALHOST,
        h => h.parse().map_err(|_| format!("bad host in `{connection}`"))?,
    };
    Ok(SocketAddr::from((ip, port)))
}

/// The simulated PX4 child for the autopilot's `connection` (`udpin:HOST:PORT`), on the
/// fleet's `datum`, at `start` (`[live] start`: x, y, heading in degrees), `airborne_m` above
/// the ground (`[live] airborne_m`), its receiver erring by `gnss`, its flight battery
/// `battery` (`[live.battery]`). With a `tap`, the airframe's true pose is written there at
/// every step (for the rendered camera). It runs through the tree's safe state, as the
/// aircraft would: the hold then talks to this twin on the same port the bridge used.
pub fn px4_child(
    connection: String,
    datum: glide_runtime::config::Datum,
    (start, airborne_m): ([f64; 3], f64),
    system_id: u8,
    (gnss, battery): (GnssNoise, SimBatteryConfig),
    tap: Option<AirframeTap>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        let bridge = bridge_addr(&connection).map_err(StartError::Factory)?;
        let at = [start[0], start[1], airborne_m];
        let cfg = SimPx4Config { datum, system_id, gnss, battery: battery.clone(), ..SimPx4Config::default() };
        Ok((Px4SimActor, (bridge, cfg, at, tap.clone(), ctx.panels().clone())))
    })
    .runs_through_safe_state()
}

struct Px4SimActor;

impl Actor for Px4SimActor {
    type Msg = String;
    type State = JoinHandle<()>;
    type Arguments = (SocketAddr, SimPx4Config, [f64; 3], Option<AirframeTap>, PanelBoard);

    async fn pre_start(
        &self,
        myself: ActorRef<String>,
        (bridge, cfg, start, tap, panels): Self::Arguments,
    ) -> Result<JoinHandle<()>, ActorProcessingErr> {
        let socket = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).await?;
        socket.connect(bridge).await?;
        let origin = Vector3::new(start[0], start[1], 0.0);
        let cfg = SimPx4Config { local_origin_enu_m: origin, ..cfg };
        let px4 = SimPx4::new(cfg, None);
        let model = ScoutModel::new(ScoutLimits::default(), start);
        Ok(tokio::spawn(async move {
            if let Err(e) = serve(socket, px4, model, tap, panels).await {
                let _ = myself.cast(e);
            }
        }))
    }

    async fn post_stop(&self, _myself: ActorRef<String>, task: &mut JoinHandle<()>) -> Result<(), ActorProcessingErr> {
        task.abort();
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<String>,
        why: String,
        _st: &mut JoinHandle<()>,
    ) -> Result<(), ActorProcessingErr> {
        Err(format!("simulated PX4: {why}").into())
    }
}

async fn serve(
    socket: UdpSocket,
    mut px4: SimPx4,
    mut model: ScoutModel,
    tap: Option<AirframeTap>,
    panels: PanelBoard,
) -> Result<(), String> {
    let mut every = tokio::time::interval(Duration::from_secs_f64(1.0 / RATE_HZ));
    let mut next_panel = Instant::now();
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut buf = vec![0u8; 2048];
    let mut last = Instant::now();
    loop {
        tokio::select! {
            r = socket.recv(&mut buf) => {
                // Nobody listening yet (the bridge starts after us): ICMP refusals are normal.
                let Ok(n) = r else { continue };
                for reply in px4.receive(&buf[..n], monotonic_us()) {
                    let _ = socket.send(&reply).await;
                }
            }
            _ = every.tick() => {
                let now = Instant::now();
                let dt = now.duration_since(last).as_secs_f64().min(0.1);
                last = now;
                let setpoint = px4.flight_setpoint_enu_m().map_or(model.position, |sp| [sp.x, sp.y, sp.z]);
                model.step(dt, setpoint);
                let attitude = model.attitude();
                px4.set_pose(SimPose {
                    position_enu_m: Vector3::from(model.position),
                    velocity_enu_mps: Vector3::from(model.velocity),
                    attitude,
                    height_above_ground_m: model.position[2],
                });
                if now >= next_panel {
                    next_panel = now + PANEL_PERIOD;
                    panels.publish(PANEL, &Px4Panel {
                        mode: format!("{:?}", px4.mode()),
                        armed: px4.armed(),
                        position_enu_m: model.position,
                        mission_current: px4.mission_current(),
                    });
                }
                if let Some(tap) = &tap {
                    let pose = TruePose { position_enu_m: model.position, attitude_flu_to_enu: attitude, ground_z_m: 0.0 };
                    *tap.lock().map_err(|_| "airframe tap poisoned".to_string())? = Some(pose);
                }
                for frame in px4.telemetry(monotonic_us()) {
                    if let Err(e) = socket.send(&frame).await {
                        if e.kind() != std::io::ErrorKind::ConnectionRefused {
                            return Err(e.to_string());
                        }
                    }
                }
            }
        }
    }
}
