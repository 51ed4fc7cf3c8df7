//! Replay: each core of a recorded lock-step mission stepped alone on its recorded inputs.
//!
//! The cores of the UGV's flow keep no state between them (the flow hands each delivery to
//! one node; [`glide_roles::ugv::UgvFlow::handle`]), so a fresh flow built from the
//! recording's [`FlowSetup`] and given every recorded (time, input) in order — each core its
//! own sequence — emits what the recorded one did, bit for bit on the machine that recorded.
//! The caller compares; a changed setting (`planner.lambda`) shows where decisions part.

use glide_messages::area::AreaError;
use glide_roles::lockstep::Flow;
use glide_roles::ugv::{Delivery, UgvFlow, UgvOutput};

use crate::record::FlowSetup;

/// A fresh flow stepping recorded inputs one core at a time.
#[derive(Debug)]
pub struct CoreReplay {
    flow: UgvFlow,
}

impl CoreReplay {
    /// The flow of `setup`.
    pub fn new(setup: &FlowSetup) -> Result<Self, AreaError> {
        Ok(Self { flow: setup.build()? })
    }

    /// The node of `input` handles it at `t_us`; what it emits goes to `outputs` (cleared
    /// first), in order.
    pub fn step(&mut self, t_us: u64, input: Delivery, outputs: &mut Vec<UgvOutput>) {
        outputs.clear();
        self.flow.handle(t_us, input, &mut |o| outputs.push(o));
    }
}
