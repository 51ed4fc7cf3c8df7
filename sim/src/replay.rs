//! Replay: each core of a recorded lock-step mission stepped alone on its recorded inputs.
//!
//! The cores of the UGV's flow keep no state between them (the flow hands each delivery to
//! one node; [`glide_roles::ugv::UgvFlow::handle`]), so a fresh flow built from the
//! recording's [`FlowSetup`] and given every recorded (time, input) in order — each core its
//! own sequence — emits what the recorded one did, bit for bit on the machine that recorded.
//! A replay may also start at a [`Keyframe`]: the same flow with every node's recorded state
//! taken up ([`CoreReplay::from_keyframe`]), given the inputs recorded after it, or take up
//! one node's recorded state alone ([`CoreReplay::take_up`], a live vehicle's per-node
//! keyframes). The caller compares; a changed setting (`planner.lambda`) shows where
//! decisions part.

use glide_roles::lockstep::Flow;
use glide_roles::ugv::{Delivery, NodeState, RestoreError, UgvFlow, UgvFlowState, UgvNode, UgvOutput};

use crate::record::{FlowSetup, Keyframe};

/// Why a replay's flow could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayError {
    /// The recorded operating area is not a simple polygon.
    Area(glide_messages::area::AreaError),
    /// The keyframe does not fit the flow of the setup.
    Keyframe(RestoreError),
}

impl std::fmt::Display for ReplayError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReplayError::Area(e) => write!(f, "the recorded area: {e}"),
            ReplayError::Keyframe(e) => write!(f, "the keyframe does not fit the setup's flow: {e}"),
        }
    }
}

impl std::error::Error for ReplayError {}

/// A fresh flow stepping recorded inputs one core at a time.
#[derive(Debug)]
pub struct CoreReplay {
    flow: UgvFlow,
}

impl CoreReplay {
    /// The flow of `setup`.
    pub fn new(setup: &FlowSetup) -> Result<Self, ReplayError> {
        Ok(Self { flow: setup.build().map_err(ReplayError::Area)? })
    }

    /// The flow of `setup` standing as `keyframe` recorded it: each node keeps the
    /// (possibly changed) settings of `setup` and takes up the recorded state.
    pub fn from_keyframe(setup: &FlowSetup, keyframe: Keyframe) -> Result<Self, ReplayError> {
        let mut replay = Self::new(setup)?;
        replay.flow.restore(keyframe.flow).map_err(ReplayError::Keyframe)?;
        Ok(replay)
    }

    /// The node of `input` handles it at `t_us`; what it emits goes to `outputs` (cleared
    /// first), in order.
    pub fn step(&mut self, t_us: u64, input: Delivery, outputs: &mut Vec<UgvOutput>) {
        outputs.clear();
        self.flow.handle(t_us, input, &mut |o| outputs.push(o));
    }

    /// Start `node` afresh, as `setup` builds it, as a live vehicle's actor does when it
    /// restarts; the other nodes keep their state. The planner keeps its plan counter (the
    /// live planner numbers plans across restarts); a sink has no state to lose.
    pub fn restart(&mut self, node: UgvNode, setup: &FlowSetup) -> Result<(), ReplayError> {
        let Some(mut fresh) = setup.build().map_err(ReplayError::Area)?.snapshot().node(node) else { return Ok(()) };
        if let NodeState::Planner { plan_seq, .. } = &mut fresh {
            *plan_seq = self.flow.snapshot().plan_seq;
        }
        self.take_up(fresh)
    }

    /// Put `state` in its node in place of what it holds; the other nodes keep theirs. A
    /// state that does not fit the flow (a mapping of other settings, scout tasking in a
    /// flow without a scout) is refused and the flow left as it was.
    pub fn take_up(&mut self, state: NodeState) -> Result<(), ReplayError> {
        let mut flow = self.flow.snapshot();
        flow.set_node(state);
        self.flow.restore(flow).map_err(ReplayError::Keyframe)
    }

    /// The state of every node now (the wiring's stays as it started: replay steps the
    /// nodes, it routes nothing).
    pub fn snapshot(&self) -> UgvFlowState {
        self.flow.snapshot()
    }
}
