//! The lock-step executor: a role's flow run as a discrete-event system in simulated time.
//!
//! Time advances only when the caller says so ([`LockStep::advance`]), to the nominal
//! instants of the role's clocks (each core's period in integer microseconds, the
//! simulated hardware's rates). At one instant, work proceeds in **microsteps**: every
//! delivery pending in a microstep is handled, and whatever the handlers emit is routed
//! into the next microstep, until nothing is pending. Within a microstep each node
//! takes its deliveries in a canonical order — by sender (its rank), then by the order the
//! sender emitted them — so the order in which *nodes* are processed cannot change what
//! any node sees: [`LockStep::permute`] shuffles it to show exactly that.
//!
//! The queue reuses its buffers: once they have grown to the flow's largest microstep,
//! stepping allocates nothing.

use crate::Edge;

/// A role's flow as the lock-step executor runs it: its nodes (the cores and the sinks
/// towards the simulated hardware), how outputs are routed, and how each node handles a
/// delivery.
pub trait Flow {
    /// An input to one node.
    type Delivery;
    /// An output of a node or of a source outside the flow.
    type Output;
    /// The number of nodes; nodes are ranked `0..node_count()`.
    fn node_count(&self) -> usize;
    /// The node `delivery` goes to.
    fn node_of(&self, delivery: &Self::Delivery) -> usize;
    /// Route `out` to the inputs it feeds.
    fn route(&mut self, out: Self::Output, deliver: &mut dyn FnMut(Edge, Self::Delivery));
    /// The receiving node handles `delivery` at `now_us`, emitting its outputs.
    fn handle(&mut self, now_us: u64, delivery: Self::Delivery, emit: &mut dyn FnMut(Self::Output));
}

/// Why settling an instant stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LockStepError {
    /// Deliveries kept producing deliveries at one instant past the microstep limit: the
    /// flow has a cycle that never settles.
    Unsettled {
        /// The instant, microseconds.
        at_us: u64,
        /// Microsteps run.
        microsteps: u32,
    },
}

impl std::fmt::Display for LockStepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LockStepError::Unsettled { at_us, microsteps } => {
                write!(f, "the flow did not settle at {at_us} us after {microsteps} microsteps (a delivery cycle)")
            }
        }
    }
}

impl std::error::Error for LockStepError {}

#[derive(Debug)]
struct Pending<D> {
    node: u32,
    sender: u32,
    index: u32,
    delivery: Option<D>,
}

/// The executor: a flow, the simulated time and the pending deliveries.
#[derive(Debug)]
pub struct LockStep<F: Flow> {
    flow: F,
    now_us: u64,
    current: Vec<Pending<F::Delivery>>,
    next: Vec<Pending<F::Delivery>>,
    outputs: Vec<F::Output>,
    order: Vec<usize>,
    emitted: u32,
    shuffle: Option<u64>,
    max_microsteps: u32,
}

impl<F: Flow> LockStep<F> {
    /// An executor of `flow` at time 0.
    pub fn new(flow: F) -> Self {
        let n = flow.node_count();
        Self {
            flow,
            now_us: 0,
            current: Vec::new(),
            next: Vec::new(),
            outputs: Vec::new(),
            order: (0..n).collect(),
            emitted: 0,
            shuffle: None,
            max_microsteps: 64,
        }
    }

    /// Process the nodes of each microstep in an order drawn from `seed` (a test of the
    /// flow: the outcome must not change).
    pub fn permute(mut self, seed: u64) -> Self {
        self.shuffle = Some(seed | 1);
        self
    }

    /// The flow.
    pub fn flow(&self) -> &F {
        &self.flow
    }

    /// The flow, to read or reset its sinks.
    pub fn flow_mut(&mut self) -> &mut F {
        &mut self.flow
    }

    /// The current simulated time, microseconds.
    pub fn now_us(&self) -> u64 {
        self.now_us
    }

    /// Move time to `now_us` (never backwards: an earlier time is ignored).
    pub fn advance(&mut self, now_us: u64) {
        self.now_us = self.now_us.max(now_us);
    }

    /// An output of a source outside the flow (`sender`: its rank, above the nodes'),
    /// routed now into the current microstep.
    pub fn inject(&mut self, sender: u32, out: F::Output) {
        let from = self.current.len();
        let (current, emitted) = (&mut self.current, &mut self.emitted);
        self.flow.route(out, &mut |_, d| {
            current.push(Pending { node: u32::MAX, sender, index: *emitted, delivery: Some(d) });
            *emitted += 1;
        });
        resolve(&self.flow, &mut self.current[from..]);
    }

    /// A delivery from a source outside the flow (a clock tick), into the current microstep.
    pub fn deliver(&mut self, sender: u32, delivery: F::Delivery) {
        let node = self.flow.node_of(&delivery) as u32;
        self.current.push(Pending { node, sender, index: self.emitted, delivery: Some(delivery) });
        self.emitted += 1;
    }

    /// Run microsteps at the current instant until nothing is pending.
    pub fn settle(&mut self) -> Result<(), LockStepError> {
        let mut microsteps = 0;
        while !self.current.is_empty() {
            if microsteps == self.max_microsteps {
                self.current.clear();
                return Err(LockStepError::Unsettled { at_us: self.now_us, microsteps });
            }
            self.microstep();
            microsteps += 1;
        }
        self.emitted = 0;
        Ok(())
    }

    fn microstep(&mut self) {
        self.current.sort_unstable_by_key(|p| (p.node, p.sender, p.index));
        if let Some(state) = &mut self.shuffle {
            for i in (1..self.order.len()).rev() {
                *state ^= *state << 13;
                *state ^= *state >> 7;
                *state ^= *state << 17;
                self.order.swap(i, (*state % (i as u64 + 1)) as usize);
            }
        }
        self.emitted = 0;
        for k in 0..self.order.len() {
            let node = self.order[k] as u32;
            let start = self.current.partition_point(|p| p.node < node);
            let end = self.current.partition_point(|p| p.node <= node);
            for i in start..end {
                let Some(delivery) = self.current[i].delivery.take() else { continue };
                let outputs = &mut self.outputs;
                self.flow.handle(self.now_us, delivery, &mut |o| outputs.push(o));
                for out in self.outputs.drain(..) {
                    let (next, emitted) = (&mut self.next, &mut self.emitted);
                    self.flow.route(out, &mut |_, d| {
                        next.push(Pending { node: u32::MAX, sender: node, index: *emitted, delivery: Some(d) });
                        *emitted += 1;
                    });
                }
            }
        }
        resolve(&self.flow, &mut self.next);
        self.current.clear();
        std::mem::swap(&mut self.current, &mut self.next);
    }
}

/// Fill in each pending delivery's node (routing holds the flow mutably, so targets are
/// looked up once it is done).
fn resolve<F: Flow>(flow: &F, pending: &mut [Pending<F::Delivery>]) {
    for p in pending {
        if let Some(d) = &p.delivery {
            p.node = flow.node_of(d) as u32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Node 0 doubles what it gets and sends it on to nodes 1 and 2 while below a limit;
    /// node 1 echoes odd values back to node 0 and tells node 2; node 2 only records. Nodes 0
    /// and 1 both feed node 2 in the same microsteps. Sources outside feed nodes 0 and 1.
    #[derive(Default)]
    struct PingPong {
        seen: [Vec<(u64, u64)>; 3],
    }

    impl Flow for PingPong {
        type Delivery = (usize, u64);
        type Output = (usize, u64);
        fn node_count(&self) -> usize {
            3
        }
        fn node_of(&self, d: &(usize, u64)) -> usize {
            d.0
        }
        fn route(&mut self, out: (usize, u64), deliver: &mut dyn FnMut(Edge, (usize, u64))) {
            deliver(Edge::Event, out);
        }
        fn handle(&mut self, now_us: u64, (node, v): (usize, u64), emit: &mut dyn FnMut((usize, u64))) {
            self.seen[node].push((now_us, v));
            if node == 0 && v < 100 {
                emit((1, v * 2));
                emit((1, v * 2 + 1));
                emit((2, v));
            } else if node == 1 {
                emit((2, 10_000 + v));
                if v % 2 == 1 && v < 50 {
                    emit((0, v));
                }
            }
        }
    }

    fn run(seed: Option<u64>) -> [Vec<(u64, u64)>; 3] {
        let mut ex = LockStep::new(PingPong::default());
        if let Some(s) = seed {
            ex = ex.permute(s);
        }
        for t in 0..20u64 {
            ex.advance(t * 1000);
            ex.inject(7, (0, t + 1));
            ex.deliver(8, (1, t));
            ex.inject(9, (1, 1000 + t));
            ex.settle().unwrap();
        }
        let f = ex.flow_mut();
        std::mem::take(&mut f.seen)
    }

    #[test]
    fn node_processing_order_does_not_change_what_nodes_see() {
        let base = run(None);
        assert!(base[0].len() > 20 && base[1].len() > 40 && base[2].len() > 60, "{base:?}");
        for seed in 0..20 {
            assert_eq!(run(Some(seed)), base, "seed {seed}");
        }
    }

    #[test]
    fn deliveries_are_handled_at_the_instant_in_sender_order() {
        let seen = run(None);
        // At t = 0: node 1 first takes the tick (sender 8) then the injection (sender 9),
        // then, a microstep later, node 0's two outputs.
        let at0: Vec<u64> = seen[1].iter().filter(|(t, _)| *t == 0).map(|(_, v)| *v).collect();
        assert_eq!(&at0[..4], &[0, 1000, 2, 3]);
        assert!(seen[1].iter().all(|(t, _)| t % 1000 == 0));
    }

    struct Cycle;

    impl Flow for Cycle {
        type Delivery = ();
        type Output = ();
        fn node_count(&self) -> usize {
            1
        }
        fn node_of(&self, _: &()) -> usize {
            0
        }
        fn route(&mut self, _: (), deliver: &mut dyn FnMut(Edge, ())) {
            deliver(Edge::Event, ());
        }
        fn handle(&mut self, _: u64, _: (), emit: &mut dyn FnMut(())) {
            emit(());
        }
    }

    #[test]
    fn a_cycle_that_never_settles_is_an_error_not_a_hang() {
        let mut ex = LockStep::new(Cycle);
        ex.advance(5);
        ex.deliver(1, ());
        assert_eq!(ex.settle(), Err(LockStepError::Unsettled { at_us: 5, microsteps: 64 }));
        ex.settle().unwrap();
    }
}
