//! A probe actor and helpers shared by the supervisor tests.

#![allow(dead_code, unreachable_pub)]

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_runtime::supervisor::{ChildSpec, OperatorReset, RestartType, SafeState, TreeEvent};
use ractor::{Actor, ActorProcessingErr, ActorRef, RpcReplyPort};
use tokio::sync::{broadcast, Semaphore};

/// Liveness deadline for anything the tests wait on: generous, never a speed assertion.
pub const DEADLINE: Duration = Duration::from_secs(30);

/// What the probe can be asked to do.
pub enum ProbeMsg {
    /// Add to the counter.
    Add(u64),
    /// Read the counter.
    Get(RpcReplyPort<u64>),
    /// Panic in the handler.
    Panic,
    /// Return an error from the handler.
    Fail,
    /// Wait for one permit of the gate, then panic (to strand messages in the mailbox).
    BlockThenPanic(Arc<Semaphore>),
}

/// A shared, ordered record of lifecycle callbacks ("start a", "stop b").
#[derive(Clone, Default)]
pub struct Journal(Arc<Mutex<Vec<String>>>);

impl Journal {
    pub fn push(&self, s: String) {
        self.0.lock().unwrap().push(s);
    }
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().unwrap())
    }
}

/// How the probe's `pre_start` behaves.
#[derive(Clone, Default)]
pub struct StartPlan {
    /// Panic in this many `pre_start`s before succeeding.
    pub panics_left: Arc<AtomicU32>,
    /// When set, each `pre_start` after the first waits for one permit.
    pub gate: Option<Arc<Semaphore>>,
    /// `pre_start` calls so far.
    pub calls: Arc<AtomicU32>,
    /// `post_stop` never returns (a wedged actor).
    pub hang_on_stop: bool,
}

pub struct Probe {
    name: String,
    journal: Journal,
    plan: StartPlan,
}

impl Actor for Probe {
    type Msg = ProbeMsg;
    type State = u64;
    type Arguments = ();

    async fn pre_start(&self, _myself: ActorRef<ProbeMsg>, _args: ()) -> Result<u64, ActorProcessingErr> {
        let call = self.plan.calls.fetch_add(1, Ordering::SeqCst) + 1;
        if let (Some(gate), true) = (&self.plan.gate, call > 1) {
            gate.acquire().await.expect("gate open").forget();
        }
        if self.plan.panics_left.load(Ordering::SeqCst) > 0 {
            self.plan.panics_left.fetch_sub(1, Ordering::SeqCst);
            panic!("probe {} refuses to start", self.name);
        }
        self.journal.push(format!("start {}", self.name));
        Ok(0)
    }

    async fn post_stop(&self, _myself: ActorRef<ProbeMsg>, _state: &mut u64) -> Result<(), ActorProcessingErr> {
        self.journal.push(format!("stop {}", self.name));
        if self.plan.hang_on_stop {
            std::future::pending::<()>().await;
        }
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<ProbeMsg>,
        msg: ProbeMsg,
        state: &mut u64,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            ProbeMsg::Add(n) => *state += n,
            ProbeMsg::Get(reply) => {
                let _ = reply.send(*state);
            }
            ProbeMsg::Panic => panic!("probe {} told to panic", self.name),
            ProbeMsg::Fail => return Err(format!("probe {} told to fail", self.name).into()),
            ProbeMsg::BlockThenPanic(gate) => {
                gate.acquire().await.expect("gate open").forget();
                panic!("probe {} released to panic", self.name);
            }
        }
        Ok(())
    }
}

/// A probe child.
pub fn probe(name: &str, restart: RestartType, journal: &Journal, plan: StartPlan) -> ChildSpec {
    let (n, j) = (name.to_string(), journal.clone());
    ChildSpec::new(name, restart, move |_ctx| {
        Ok((Probe { name: n.clone(), journal: j.clone(), plan: plan.clone() }, ()))
    })
}

/// Wait for the first event matching `want`, skipping others.
pub async fn wait_for(rx: &mut broadcast::Receiver<TreeEvent>, want: impl Fn(&TreeEvent) -> bool) -> TreeEvent {
    tokio::time::timeout(DEADLINE, async {
        loop {
            match rx.recv().await {
                Ok(e) if want(&e) => return e,
                Ok(_) => {}
                Err(broadcast::error::RecvError::Lagged(_)) => {}
                Err(broadcast::error::RecvError::Closed) => panic!("event stream closed"),
            }
        }
    })
    .await
    .expect("event within the liveness deadline")
}

/// Wait for `Started { path, incarnation }`.
pub async fn started(rx: &mut broadcast::Receiver<TreeEvent>, path: &str, incarnation: u64) {
    wait_for(rx, |e| matches!(e, TreeEvent::Started { path: p, incarnation: i } if p == path && *i == incarnation))
        .await;
}

/// A safe-state hook that records how often it was engaged and ticks while it holds.
#[derive(Clone, Default)]
pub struct RecordingHook {
    pub engaged: Arc<AtomicU32>,
    pub ticks: Arc<AtomicU32>,
    pub released: Arc<AtomicU32>,
}

impl SafeState for RecordingHook {
    fn name(&self) -> &str {
        "recording"
    }
    fn hold(&self, reset: &OperatorReset) {
        self.engaged.fetch_add(1, Ordering::SeqCst);
        while !reset.wait_timeout(Duration::from_millis(5)) {
            self.ticks.fetch_add(1, Ordering::SeqCst);
        }
        self.released.fetch_add(1, Ordering::SeqCst);
    }
}

/// Poll `cond` on real time until it holds or the deadline passes (for the hook thread,
/// which runs outside tokio's clock).
pub fn eventually(cond: impl Fn() -> bool) -> bool {
    let end = std::time::Instant::now() + DEADLINE;
    while std::time::Instant::now() < end {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}
