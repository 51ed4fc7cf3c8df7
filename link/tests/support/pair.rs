//! Two endpoints wired back to back on a perfect, instant medium with instant commits,
//! for targeted tests that step exactly what they need; every frame passes a tap that
//! may drop it.

use std::collections::VecDeque;

use glide_link::{Delivered, DeliveryConfig, Endpoint, EndpointSetup, Input, Keyring, Output, Restored, Stream};
use glide_messages::VehicleId;

/// Which of the two.
pub const A: usize = 0;
/// Which of the two.
pub const B: usize = 1;

pub fn endpoint(
    me: VehicleId,
    epoch: u32,
    peers: &[VehicleId],
    keyring: &Keyring,
    restored: Restored,
    now: u64,
) -> Endpoint {
    let setup = EndpointSetup {
        vehicle: me,
        epoch,
        peers: peers.to_vec(),
        config: DeliveryConfig::default(),
        salt: [epoch as u8; 16],
    };
    Endpoint::new(setup, keyring.clone(), restored, now)
}

pub struct Pair {
    pub eps: [Endpoint; 2],
    pub now: u64,
    pub delivered: [Vec<Delivered>; 2],
    pub acknowledged: [Vec<(Stream, u32, u64)>; 2],
    /// Every frame put on the wire, by the side it was for.
    pub wire: Vec<(usize, Vec<u8>)>,
    /// Frames to a side are dropped while this is set for it.
    pub cut: [bool; 2],
    /// Commits answer at once while set; otherwise their tokens wait here.
    pub instant_commits: bool,
    pub held_commits: [Vec<u64>; 2],
    queue: VecDeque<(usize, Vec<u8>)>,
}

impl Pair {
    pub fn new(a: Endpoint, b: Endpoint) -> Pair {
        Pair {
            eps: [a, b],
            now: 1_000_000,
            delivered: [Vec::new(), Vec::new()],
            acknowledged: [Vec::new(), Vec::new()],
            wire: Vec::new(),
            cut: [false, false],
            instant_commits: true,
            held_commits: [Vec::new(), Vec::new()],
            queue: VecDeque::new(),
        }
    }

    /// Feed one input to a side and route everything that follows until the wire is quiet.
    pub fn input(&mut self, side: usize, input: Input<'_>) {
        let outputs = self.eps[side].handle(self.now, input);
        self.route(side, outputs);
        self.drain();
    }

    fn route(&mut self, side: usize, outputs: Vec<Output>) {
        let mut commits = Vec::new();
        for output in outputs {
            match output {
                Output::Transmit { frame, .. } => {
                    let to = 1 - side;
                    self.wire.push((to, frame.to_vec()));
                    if !self.cut[to] {
                        self.queue.push_back((to, frame.to_vec()));
                    }
                }
                Output::Deliver(d) => self.delivered[side].push(d),
                Output::Persist(p) => commits.push(p.token),
                Output::Acknowledged { stream, epoch, cumulative, .. } => {
                    self.acknowledged[side].push((stream, epoch, cumulative))
                }
                Output::Expired(_) => {}
            }
        }
        for token in commits {
            if self.instant_commits {
                let outputs = self.eps[side].handle(self.now, Input::Durable(token));
                self.route(side, outputs);
            } else {
                self.held_commits[side].push(token);
            }
        }
    }

    fn drain(&mut self) {
        while let Some((to, bytes)) = self.queue.pop_front() {
            let outputs = self.eps[to].handle(self.now, Input::Received(&bytes));
            self.route(to, outputs);
        }
    }

    /// Let time pass to `until`, ticking each side at its deadlines.
    pub fn run_until(&mut self, until: u64) {
        loop {
            let next = (0..2).filter_map(|s| self.eps[s].next_deadline(self.now)).min();
            match next {
                Some(t) if t <= until => {
                    self.now = self.now.max(t);
                    for side in 0..2 {
                        if self.eps[side].next_deadline(self.now).is_some_and(|d| d <= self.now) {
                            self.input(side, Input::Tick);
                        }
                    }
                }
                _ => break,
            }
        }
        self.now = self.now.max(until);
    }
}
