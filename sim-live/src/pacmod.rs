//! The `pacmod-sim` child: the simulated PACMOD at the far end of a CAN-over-UDP tunnel
//! (cannelloni's format), for a ground vehicle whose drive-by-wire runs in another process
//! with `[drive_by_wire] can_over_udp`. It binds where the vehicle's tunnel sends and sends
//! PACMOD's reports to where the vehicle's tunnel binds; the world steps the cart under what
//! this PACMOD applies. It runs through the tree's safe state, as PACMOD would.

use std::net::SocketAddr;

use glide_drive_by_wire::actor::SharedPacmod;
use glide_drive_by_wire::bus::UdpCanBus;
use glide_drive_by_wire::sim_pacmod::serve_udp;
use glide_runtime::supervisor::{ChildSpec, RestartType};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

/// The child's name (`ugv-twin/pacmod-sim`).
pub const CHILD_NAME: &str = "pacmod-sim";

/// The child serving `pacmod` on `bind`, its reports sent to `peer` (the vehicle's tunnel).
pub fn pacmod_child(pacmod: SharedPacmod, bind: SocketAddr, peer: SocketAddr) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| Ok((PacmodSimActor, (pacmod.clone(), bind, peer))))
        .runs_through_safe_state()
}

struct PacmodSimActor;

impl Actor for PacmodSimActor {
    type Msg = String;
    type State = JoinHandle<()>;
    type Arguments = (SharedPacmod, SocketAddr, SocketAddr);

    async fn pre_start(
        &self,
        myself: ActorRef<String>,
        (pacmod, bind, peer): Self::Arguments,
    ) -> Result<JoinHandle<()>, ActorProcessingErr> {
        let bus = UdpCanBus::open(bind, peer)?;
        tracing::info!(%bind, %peer, "simulated PACMOD on CAN over UDP");
        Ok(tokio::spawn(async move {
            let Err(e) = serve_udp(pacmod, bus).await;
            let _ = myself.cast(e.to_string());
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
        Err(format!("simulated PACMOD: {why}").into())
    }
}
