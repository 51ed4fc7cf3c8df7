//! Which vehicles each kind of message is for.
//!
//! What a vehicle sends goes only to the vehicles that use it, so that a peer that never
//! consumes a stream (and may be away for the whole mission) cannot fill the outbox with
//! messages that would wait for it forever: victims, obstacle reports, observed areas and
//! recovery requests go to the ground vehicles; a scout task to the scout it names;
//! vehicle states and heartbeats (latest only, one entry each) to every peer.

use glide_messages::{MessageKind, VehicleId, WireMessage};
use glide_params::{FleetConfig, Role};

/// The destinations of each kind of message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Routes {
    peers: Vec<VehicleId>,
    by_kind: Vec<(MessageKind, Vec<VehicleId>)>,
}

impl Routes {
    /// Every kind to every one of `peers` (a scout task to its scout).
    pub fn to_all(peers: Vec<VehicleId>) -> Routes {
        Routes { peers, by_kind: Vec::new() }
    }

    /// Send `kind` to `dests` only.
    pub fn with(mut self, kind: MessageKind, dests: Vec<VehicleId>) -> Routes {
        self.by_kind.retain(|(k, _)| *k != kind);
        self.by_kind.push((kind, dests));
        self
    }

    /// The fleet's routes for vehicle `me` (see the [module](self) docs).
    pub fn for_fleet(fleet: &FleetConfig, me: VehicleId) -> Routes {
        let peers: Vec<VehicleId> = fleet.vehicles.iter().map(|v| VehicleId(v.id)).filter(|id| *id != me).collect();
        let ugvs: Vec<VehicleId> = fleet
            .vehicles
            .iter()
            .filter(|v| v.role == Role::Ugv)
            .map(|v| VehicleId(v.id))
            .filter(|id| *id != me)
            .collect();
        let mut routes = Routes::to_all(peers);
        for kind in [
            MessageKind::VictimDetection,
            MessageKind::ObstacleReport,
            MessageKind::ObservedArea,
            MessageKind::RecoveryRequest,
        ] {
            routes = routes.with(kind, ugvs.clone());
        }
        routes
    }

    /// Every peer.
    pub fn peers(&self) -> &[VehicleId] {
        &self.peers
    }

    /// The destinations of `msg`.
    pub fn of(&self, msg: &WireMessage) -> Vec<VehicleId> {
        if let WireMessage::ScoutTask(task) = msg {
            return self.peers.iter().copied().filter(|p| *p == task.scout).collect();
        }
        match self.by_kind.iter().find(|(k, _)| *k == msg.kind()) {
            Some((_, dests)) => dests.iter().copied().filter(|d| self.peers.contains(d)).collect(),
            None => self.peers.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::wire::{Heartbeat, Meta, ObjectClass, ScoutTask, VictimDetection};
    use glide_messages::Point2;

    fn meta() -> Meta {
        Meta { source: VehicleId(2), boot_epoch: 1, seq: 1, stamp_us: 0 }
    }

    #[test]
    fn victims_go_to_the_ground_vehicle_tasks_to_their_scout_heartbeats_to_all() {
        let routes = Routes::for_fleet(&FleetConfig::default(), VehicleId(2));
        let victim = WireMessage::VictimDetection(VictimDetection {
            meta: meta(),
            position: Point2::new(1.0, 2.0),
            uncertainty_m: 1.0,
            class: ObjectClass::Person,
            confidence: 0.9,
            hits: 3,
        });
        let hb = WireMessage::Heartbeat(Heartbeat {
            meta: meta(),
            uptime_s: 1,
            actors_running: 1,
            actors_total: 1,
            safe_state: false,
        });
        let task = WireMessage::ScoutTask(ScoutTask {
            meta: meta(),
            scout: VehicleId(3),
            target: Point2::new(0.0, 0.0),
            altitude_m: 15.0,
            lead_offset_m: 15.0,
        });
        assert_eq!(routes.of(&victim), vec![VehicleId(1)]);
        assert_eq!(routes.of(&hb), vec![VehicleId(1), VehicleId(3)]);
        assert_eq!(routes.of(&task), vec![VehicleId(3)]);
        // The ground vehicle sends its own victims to no one.
        assert!(Routes::for_fleet(&FleetConfig::default(), VehicleId(1)).of(&victim).is_empty());
    }
}
