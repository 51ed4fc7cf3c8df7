//! The vehicle's inter-vehicle link, as its `[link]` section says: the in-process hub
//! (the vehicle alone), or the Zenoh link through the durable outbox.

use std::sync::Arc;

use glide_link::shell::{LinkKind, ShellError, ShellSetup, ZenohLink};
use glide_messages::VehicleId;
use glide_runtime::link::{InProcessHub, SharedLink};

use crate::config::VehicleConfig;

/// The link the tree's actors use, and the Zenoh link behind it when there is one (for the
/// operator view and an orderly close).
pub(crate) struct VehicleLink {
    /// What the actors hold.
    pub(crate) link: SharedLink,
    /// The Zenoh link, when `kind = "zenoh"`.
    pub(crate) zenoh: Option<ZenohLink>,
}

/// Build `cfg`'s link (inside the tokio runtime).
pub(crate) async fn build(cfg: &VehicleConfig) -> Result<VehicleLink, ShellError> {
    let id = cfg.fleet.vehicle(&cfg.vehicle.name).map(|v| v.id).unwrap_or(0);
    match cfg.link.kind {
        LinkKind::InProcess => {
            Ok(VehicleLink { link: Arc::new(InProcessHub::new().endpoint(VehicleId(id))), zenoh: None })
        }
        LinkKind::Zenoh => {
            let setup = ShellSetup::from_config(&cfg.link, &cfg.fleet, &cfg.vehicle.name)?;
            let zenoh = ZenohLink::start(setup).await?;
            Ok(VehicleLink { link: Arc::new(zenoh.clone()), zenoh: Some(zenoh) })
        }
    }
}
