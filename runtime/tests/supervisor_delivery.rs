//! The delivery contract as a property: whatever the interleaving of sends and failures,
//! every message a handle accepted was either handled by some incarnation or counted lost,
//! and every message it did not accept came back to the sender.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use glide_runtime::supervisor::{
    Backoff, CallError, ChildSpec, Hardware, KillError, OperatorReset, RestartIntensity, RestartType, SafeState,
    Strategy as Restarts, SupervisionTree, SupervisorSpec,
};
use proptest::prelude::*;
use ractor::{Actor, ActorProcessingErr, ActorRef, RpcReplyPort};

enum Msg {
    Add,
    Get(RpcReplyPort<()>),
}

struct Counter(Arc<AtomicU64>);

impl Actor for Counter {
    type Msg = Msg;
    type State = ();
    type Arguments = ();

    async fn pre_start(&self, _myself: ActorRef<Msg>, _args: ()) -> Result<(), ActorProcessingErr> {
        Ok(())
    }

    async fn handle(&self, _myself: ActorRef<Msg>, msg: Msg, _state: &mut ()) -> Result<(), ActorProcessingErr> {
        match msg {
            Msg::Add => {
                self.0.fetch_add(1, Ordering::SeqCst);
            }
            Msg::Get(reply) => {
                let _ = reply.send(());
            }
        }
        Ok(())
    }
}

struct Never;

impl SafeState for Never {
    fn name(&self) -> &str {
        "never"
    }
    fn hold(&self, reset: &OperatorReset) {
        reset.wait();
    }
}

#[derive(Debug, Clone)]
enum Op {
    Send(u8),
    Kill,
    Yield,
}

fn op() -> impl proptest::strategy::Strategy<Value = Op> {
    prop_oneof![4 => (1u8..8).prop_map(Op::Send), 1 => Just(Op::Kill), 1 => Just(Op::Yield)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn accepted_messages_are_handled_or_counted_lost(ops in proptest::collection::vec(op(), 1..40), buffer in 1usize..6) {
        let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
        let (accepted, handled, lost, depth) = rt.block_on(async move {
            let handled = Arc::new(AtomicU64::new(0));
            let h2 = handled.clone();
            let spec = SupervisorSpec::new(Restarts::OneForOne).with_buffer(buffer).child(
                ChildSpec::new("counter", RestartType::Permanent, move |_ctx| Ok((Counter(h2.clone()), ())))
                    .with_backoff(Backoff::NONE)
                    .with_intensity(RestartIntensity { max_restarts: 1000, period: Duration::from_secs(3600) }),
            );
            let tree = SupervisionTree::new("v", spec, Arc::new(Never), Hardware::Simulated).unwrap();
            tree.start().await.unwrap();
            let h = tree.registry().handle::<Msg>("counter").unwrap();
            let mut accepted = 0u64;
            for op in ops {
                match op {
                    Op::Send(n) => {
                        for _ in 0..n {
                            match h.send(Msg::Add) {
                                Ok(()) => accepted += 1,
                                // Refused: the message is back in our hands, not lost.
                                Err(e) => assert!(matches!(e.into_inner(), Msg::Add)),
                            }
                        }
                    }
                    Op::Kill => match tree.kill("counter") {
                        Ok(()) | Err(KillError::NotRunning(_)) => {}
                        Err(e) => panic!("{e}"),
                    },
                    Op::Yield => tokio::task::yield_now().await,
                }
            }
            // Quiesce: a request answered after everything sent before it (FIFO per handle).
            let mut dropped_gets = 0;
            loop {
                match h.call(Msg::Get, Duration::from_secs(30)).await {
                    Ok(()) => break,
                    Err(CallError::Dropped) => dropped_gets += 1,
                    Err(CallError::Full) => tokio::task::yield_now().await,
                    Err(e) => panic!("{e}"),
                }
            }
            let st = tree.registry().status_of("counter").unwrap();
            tree.shutdown().await.unwrap();
            // A dropped request was accepted and lost with an incarnation: count it in.
            (accepted + dropped_gets, handled.load(Ordering::SeqCst), st.lost_messages, st.mailbox_depth)
        });
        prop_assert_eq!(handled + lost, accepted, "handled {} + lost {} != accepted {}", handled, lost, accepted);
        // Everything sent before the answered request was handled or lost: none waits.
        prop_assert_eq!(depth, 0);
    }
}
