//! The UGV's fleet inbox: every message the other vehicles send over the link, handed to
//! the role's wiring as it arrives (`UgvOutput::Fleet`), which routes obstacle reports and
//! observed areas to mapping and new victims to ordering.
//!
//! Each message is applied once by its identity: the link delivers at least once (and
//! replays every never-drop message it was told to a new subscriber, so a restarted
//! inbox, or a restarted vehicle, is told again what it had been told), and the inbox
//! drops what is not above the highest sequence it applied of its (source, epoch,
//! stream). The record outlives the inbox's restarts, as the victim list does.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use glide_messages::{VehicleId, WireMessage};
use glide_runtime::link::{Delivery, SharedLink, Subscription};
use glide_runtime::supervisor::{ChildSpec, RestartType};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

/// The child's name in the tree (`ugv/inbox`).
pub(crate) const CHILD_NAME: &str = "inbox";

/// Where each delivered message goes.
pub(crate) type FleetSink = Arc<dyn Fn(WireMessage) + Send + Sync>;

/// The highest sequence applied per (source, epoch, stream).
#[derive(Debug, Default)]
pub(crate) struct Applied(HashMap<(VehicleId, u32, u8), u64>);

impl Applied {
    /// True when `d` is to be applied (and it is recorded as applied): a message without
    /// an identity (the in-process hub), or one above its stream's highest applied.
    pub(crate) fn admit(&mut self, d: &Delivery) -> bool {
        let Some(id) = d.id else { return true };
        let top = self.0.entry((d.from, id.epoch, id.stream)).or_insert(0);
        if id.seq <= *top {
            return false;
        }
        *top = id.seq;
        true
    }
}

async fn run(mut sub: Subscription, sink: FleetSink, applied: Arc<Mutex<Applied>>) {
    while let Some(d) = sub.recv().await {
        let fresh = applied.lock().unwrap_or_else(|p| p.into_inner()).admit(&d);
        if fresh {
            sink(d.message);
        }
    }
    tracing::warn!("fleet link closed: no more reports from the UAVs");
}

/// The inbox actor: a task that drains the link's subscription.
struct Inbox;

/// What an incarnation starts from.
struct InboxArgs {
    link: SharedLink,
    sink: FleetSink,
    applied: Arc<Mutex<Applied>>,
}

impl Actor for Inbox {
    type Msg = ();
    type State = JoinHandle<()>;
    type Arguments = InboxArgs;

    async fn pre_start(&self, _: ActorRef<()>, args: InboxArgs) -> Result<Self::State, ActorProcessingErr> {
        // A restarted inbox subscribes afresh and is replayed what the link delivered;
        // what it had applied is dropped by identity.
        Ok(tokio::spawn(run(args.link.subscribe(), args.sink, args.applied)))
    }

    async fn post_stop(&self, _: ActorRef<()>, task: &mut Self::State) -> Result<(), ActorProcessingErr> {
        task.abort();
        Ok(())
    }
}

/// The inbox child (permanent).
pub(crate) fn child(link: SharedLink, sink: FleetSink) -> ChildSpec {
    let applied = Arc::new(Mutex::new(Applied::default()));
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((Inbox, InboxArgs { link: link.clone(), sink: sink.clone(), applied: applied.clone() }))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport};
    use glide_messages::{MessageKind, Point2, VehicleId};
    use glide_runtime::link::{InProcessHub, Link};
    use glide_runtime::supervisor::{Hardware, SafeStateSet, Strategy, SupervisionTree, SupervisorSpec};
    use tokio::sync::mpsc;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn every_message_from_the_fleet_reaches_the_sink_in_order() {
        let (tx, mut rx) = mpsc::unbounded_channel();
        let hub = InProcessHub::new();
        let ugv: SharedLink = Arc::new(hub.endpoint(VehicleId(1)));
        let scout = hub.endpoint(VehicleId(3));
        let spec = SupervisorSpec::new(Strategy::OneForOne).child(child(
            ugv,
            Arc::new(move |m| {
                let _ = tx.send(m);
            }),
        ));
        let tree =
            SupervisionTree::new("ugv", spec, Arc::new(SafeStateSet::new(Vec::new())), Hardware::Simulated).unwrap();
        tree.start().await.unwrap();
        let square = vec![Point2::new(0.0, 0.0), Point2::new(2.0, 0.0), Point2::new(2.0, 2.0), Point2::new(0.0, 2.0)];
        for seq in 0..3 {
            let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq, stamp_us: 0 };
            let report =
                ObstacleReport { meta, footprint: square.clone(), class: ObstacleClass::Vehicle, confidence: 0.9 };
            scout.send(WireMessage::ObstacleReport(report)).unwrap();
        }
        for seq in 0..3 {
            let got = tokio::time::timeout(Duration::from_secs(20), rx.recv()).await.expect("nothing arrived").unwrap();
            assert_eq!(got.kind(), MessageKind::ObstacleReport);
            let WireMessage::ObstacleReport(r) = got else { unreachable!() };
            assert_eq!(r.meta.seq, seq);
        }
        tree.shutdown().await.unwrap();
    }

    #[test]
    fn a_message_is_applied_once_by_its_identity() {
        use glide_runtime::link::DeliveryId;
        let meta = Meta { source: VehicleId(2), boot_epoch: 1, seq: 0, stamp_us: 0 };
        let square = vec![Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(1.0, 1.0)];
        let msg = WireMessage::ObstacleReport(ObstacleReport {
            meta,
            footprint: square,
            class: ObstacleClass::Vehicle,
            confidence: 0.9,
        });
        let d = |epoch, seq| Delivery {
            from: VehicleId(2),
            message: msg.clone(),
            id: Some(DeliveryId { epoch, stream: 3, seq }),
        };
        let mut applied = Applied::default();
        assert!(applied.admit(&d(7, 1)) && applied.admit(&d(7, 2)));
        assert!(!applied.admit(&d(7, 1)) && !applied.admit(&d(7, 2)), "a replay is dropped");
        assert!(applied.admit(&d(8, 1)), "a new boot of the source numbers afresh");
        let hub = Delivery { from: VehicleId(2), message: msg.clone(), id: None };
        assert!(applied.admit(&hub) && applied.admit(&hub), "the hub's deliveries carry no identity");
    }
}
