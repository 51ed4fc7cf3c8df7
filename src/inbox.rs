//! The UGV's fleet inbox: every message the other vehicles send over the link, handed to
//! the role's wiring as it arrives (`UgvOutput::Fleet`), which routes obstacle reports and
//! observed areas to mapping and new victims to ordering.

use std::sync::Arc;

use glide_messages::WireMessage;
use glide_runtime::link::{SharedLink, Subscription};
use glide_runtime::supervisor::{ChildSpec, RestartType};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

/// The child's name in the tree (`ugv/inbox`).
pub(crate) const CHILD_NAME: &str = "inbox";

/// Where each delivered message goes.
pub(crate) type FleetSink = Arc<dyn Fn(WireMessage) + Send + Sync>;

async fn run(mut sub: Subscription, sink: FleetSink) {
    while let Some(d) = sub.recv().await {
        sink(d.message);
    }
    tracing::warn!("fleet link closed: no more reports from the UAVs");
}

/// The inbox actor: a task that drains the link's subscription.
struct Inbox;

/// What an incarnation starts from.
struct InboxArgs {
    link: SharedLink,
    sink: FleetSink,
}

impl Actor for Inbox {
    type Msg = ();
    type State = JoinHandle<()>;
    type Arguments = InboxArgs;

    async fn pre_start(&self, _: ActorRef<()>, args: InboxArgs) -> Result<Self::State, ActorProcessingErr> {
        // A restarted inbox subscribes afresh; the victim list is the wiring's, and the UAVs'
        // outboxes redeliver what the link had not acknowledged.
        Ok(tokio::spawn(run(args.link.subscribe(), args.sink)))
    }

    async fn post_stop(&self, _: ActorRef<()>, task: &mut Self::State) -> Result<(), ActorProcessingErr> {
        task.abort();
        Ok(())
    }
}

/// The inbox child (permanent).
pub(crate) fn child(link: SharedLink, sink: FleetSink) -> ChildSpec {
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |_ctx| {
        Ok((Inbox, InboxArgs { link: link.clone(), sink: sink.clone() }))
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
}
