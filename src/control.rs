//! What a vehicle's control socket answers: the tree's requests (status, kill, hold, reset)
//! and, on a ground vehicle, the safety driver's engage, which goes to drive-by-wire.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::time::Duration;

use glide_drive_by_wire::actor::{DbwMsg, DbwPeerMsg};
use glide_drive_by_wire::core::{Mode, OperatorRequest};
use glide_runtime::control::{ControlHandler, Request, Response};
use glide_runtime::supervisor::{Peer, SupervisionTree, TreeMode};

/// How long the engage waits for drive-by-wire's status.
const STATUS_TIMEOUT: Duration = Duration::from_millis(500);

/// The vehicle's control handler.
pub(crate) struct VehicleControl {
    tree: Arc<SupervisionTree>,
    /// The ground vehicle's drive-by-wire actor (none on a UAV).
    dbw: Option<Peer<DbwPeerMsg>>,
}

impl VehicleControl {
    /// Requests to `tree`, engages to `dbw` when the vehicle has one.
    pub(crate) fn new(tree: Arc<SupervisionTree>, dbw: Option<Peer<DbwPeerMsg>>) -> Self {
        Self { tree, dbw }
    }

    /// Ask drive-by-wire to engage when it can: it stands by (firmware known, not engaged),
    /// or it holds the brake after a restart until an explicit engage.
    async fn engage(&self) -> Response {
        let Some(dbw) = &self.dbw else { return Response::refused("this vehicle has no drive-by-wire to engage") };
        if self.tree.mode() == TreeMode::SafeState {
            return Response::refused("the safe state holds: `glide reset` first");
        }
        let Some(handle) = dbw.handle() else { return Response::refused("drive-by-wire is not running") };
        match handle.call(DbwPeerMsg::Status, STATUS_TIMEOUT).await {
            Ok(status) if matches!(status.mode, Mode::Standby | Mode::Overridden | Mode::Engaged) => {
                tracing::info!(mode = ?status.mode, "the operator engages drive-by-wire");
                dbw.send(DbwPeerMsg::Input(DbwMsg::Request(OperatorRequest::Engage)));
                Response::done()
            }
            Ok(status) => Response::refused(format!("drive-by-wire cannot engage now: {:?}", status.mode)),
            Err(e) => Response::refused(format!("drive-by-wire did not answer: {e}")),
        }
    }
}

impl ControlHandler for VehicleControl {
    fn handle(&self, req: Request) -> Pin<Box<dyn Future<Output = Response> + Send + '_>> {
        match req {
            Request::Engage => Box::pin(self.engage()),
            other => self.tree.handle(other),
        }
    }
}
