//! The autopilot bridge as a child of the vehicle's supervision tree.

use glide_messages::VehicleId;
use glide_runtime::supervisor::{ChildSpec, RestartType, StartError};

use crate::actor::{AutopilotActor, AutopilotArgs, AutopilotHandle, SentObserver};
use crate::config::AutopilotConfig;

/// The child's name in the tree (`uav-scout/autopilot`).
pub const CHILD_NAME: &str = "autopilot";

/// A permanent child running the bridge for `vehicle`. `handle` is the shared core: it
/// outlives restarts (the clock estimate and telemetry history survive) and is what
/// geolocation and `glide status` read. With `glide run --simulate` the same actor runs; the
/// config's `connection` then names the simulated PX4 (PX4 SITL listens for offboard APIs on
/// UDP 14540, the default). Every message sent to PX4 is shown to `sent`, if given (the
/// flight recorder).
pub fn child(
    config: AutopilotConfig,
    vehicle: VehicleId,
    handle: AutopilotHandle,
    sent: Option<SentObserver>,
) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        Ok::<_, StartError>((
            AutopilotActor,
            AutopilotArgs {
                config: config.clone(),
                vehicle,
                handle: handle.clone(),
                alarms: Some(ctx.alarms().clone()),
                panels: Some(ctx.panels().clone()),
                sent: sent.clone(),
            },
        ))
    })
}
