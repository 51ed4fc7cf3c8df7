//! A fleet in lock-step over a simulated medium that loses, duplicates, corrupts, delays
//! (and so reorders) frames and partitions pairs of vehicles for intervals; vehicles crash
//! and restart from their durable state, modelled as the link store keeps it (a FIFO of
//! commits with random latencies; what had not committed at a crash is lost).

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, VecDeque};

use glide_link::{
    Bandwidth, Composer, DeliveryConfig, Endpoint, EndpointSetup, EntryKey, FleetKey, Input, KeyId, Keyring, MessageId,
    Outgoing, Output, Persist, Restored, Stream, StreamClass,
};
use glide_messages::{VehicleId, WireMessage};

use super::rng::Rng;

/// How the medium misbehaves.
#[derive(Debug, Clone)]
pub struct MediumConfig {
    pub loss: f64,
    pub duplicate: f64,
    pub corrupt: f64,
    pub delay_min_us: u64,
    pub delay_max_us: u64,
    /// The chance that a frame is held up for up to `stall_max_us` (a queue somewhere
    /// on the way), arriving long after those sent with it.
    pub stall: f64,
    pub stall_max_us: u64,
}

/// One simulation's set-up.
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub vehicles: Vec<VehicleId>,
    pub medium: MediumConfig,
    pub delivery: DeliveryConfig,
    pub scout_task_lifetime_us: u64,
    pub commit_latency_max_us: u64,
}

/// A message made durable by its sender.
#[derive(Debug, Clone)]
pub struct SentRecord {
    pub id: MessageId,
    pub dest: VehicleId,
    pub message: WireMessage,
    /// Global simulated time when it was sent.
    pub created_at: u64,
}

/// A message delivered to a vehicle.
#[derive(Debug, Clone)]
pub struct GotRecord {
    pub receiver: VehicleId,
    /// Which run of the receiver's process delivered it.
    pub incarnation: u32,
    pub id: MessageId,
    pub message: WireMessage,
    pub at: u64,
}

#[derive(Debug)]
enum Commit {
    Entry { entry: Outgoing, message: WireMessage, created_at: u64 },
    Marks(Persist),
    DeleteUpTo { dest: VehicleId, stream: Stream, epoch: u32, seq: u64 },
    Delete(EntryKey),
}

#[derive(Debug, Default)]
struct Durable {
    epoch: u32,
    outbox: BTreeMap<EntryKey, Outgoing>,
    marks: BTreeMap<(VehicleId, u32, Stream), u64>,
    floors: BTreeMap<VehicleId, u32>,
}

impl Durable {
    fn restored(&self) -> Restored {
        Restored {
            outbox: self.outbox.values().cloned().collect(),
            marks: self
                .marks
                .iter()
                .map(|(&(source, epoch, stream), &hwm)| glide_link::Mark { source, epoch, stream, hwm })
                .collect(),
            floors: self.floors.iter().map(|(&source, &epoch)| glide_link::Floor { source, epoch }).collect(),
        }
    }
}

/// A frame on the medium: arrival time, a tie-breaking serial, the receiving node, bytes.
type InFlight = Reverse<(u64, u64, usize, Vec<u8>)>;

/// One vehicle: its endpoint (while its process runs), composer and durable state.
pub struct Node {
    pub id: VehicleId,
    /// This vehicle's monotonic clock reads global time plus this.
    offset: u64,
    pub endpoint: Option<Endpoint>,
    composer: Composer,
    durable: Durable,
    commits: VecDeque<(u64, Commit)>,
    pub incarnation: u32,
    up_at: Option<u64>,
    /// The endpoint's next deadline in global time, as of its last step.
    deadline: Option<u64>,
}

impl Node {
    pub fn local(&self, global: u64) -> u64 {
        global + self.offset
    }
}

/// The simulation.
pub struct Sim {
    pub now: u64,
    pub rng: Rng,
    pub config: SimConfig,
    pub nodes: Vec<Node>,
    keyring: Keyring,
    medium: BinaryHeap<InFlight>,
    medium_serial: u64,
    /// (start, end, a, b): a and b cannot reach each other in [start, end).
    pub partitions: Vec<(u64, u64, VehicleId, VehicleId)>,
    pub sent: Vec<SentRecord>,
    pub got: Vec<GotRecord>,
    /// Frames the medium dropped, duplicated, corrupted.
    pub dropped: u64,
    pub lost_uncommitted: u64,
    /// Frames injected by a test, as if from outside the fleet.
    pub injected: Vec<(u64, usize, Vec<u8>)>,
}

pub fn fleet_keyring() -> Keyring {
    Keyring::new(KeyId(1), &FleetKey::from_bytes([0x5A; 32]))
}

impl Sim {
    pub fn new(seed: u64, config: SimConfig) -> Sim {
        let mut rng = Rng::new(seed);
        let keyring = fleet_keyring();
        let mut nodes = Vec::new();
        for &id in &config.vehicles {
            let offset = rng.range(0, 1 << 40);
            let durable = Durable { epoch: 1, ..Durable::default() };
            let setup = EndpointSetup {
                vehicle: id,
                epoch: 1,
                peers: config.vehicles.clone(),
                config: config.delivery.clone(),
                salt: rng.bytes(),
            };
            let endpoint = Endpoint::new(setup, keyring.clone(), Restored::default(), offset);
            let composer = Composer::new(id, 1, keyring.clone(), config.scout_task_lifetime_us);
            nodes.push(Node {
                id,
                offset,
                endpoint: Some(endpoint),
                composer,
                durable,
                commits: VecDeque::new(),
                incarnation: 0,
                up_at: None,
                deadline: Some(0),
            });
        }
        Sim {
            now: 0,
            rng,
            config,
            nodes,
            keyring,
            medium: BinaryHeap::new(),
            medium_serial: 0,
            partitions: Vec::new(),
            sent: Vec::new(),
            got: Vec::new(),
            dropped: 0,
            lost_uncommitted: 0,
            injected: Vec::new(),
        }
    }

    pub fn index(&self, id: VehicleId) -> usize {
        self.nodes.iter().position(|n| n.id == id).expect("a vehicle of the fleet")
    }

    pub fn keyring(&self) -> &Keyring {
        &self.keyring
    }

    fn partitioned(&self, a: VehicleId, b: VehicleId) -> bool {
        self.partitions
            .iter()
            .any(|&(s, e, x, y)| self.now >= s && self.now < e && ((x, y) == (a, b) || (x, y) == (b, a)))
    }

    fn schedule_commit(&mut self, node: usize, commit: Commit) {
        let latency = self.rng.range(0, self.config.commit_latency_max_us + 1);
        let last = self.nodes[node].commits.back().map_or(0, |(t, _)| *t);
        let due = last.max(self.now + latency);
        self.nodes[node].commits.push_back((due, commit));
    }

    /// The application on vehicle `from` sends `msg` to `dest`: numbered and sealed now,
    /// handed to the endpoint once its commit completes. Ignored while `from` is down.
    pub fn send(&mut self, from: VehicleId, dest: VehicleId, msg: WireMessage) {
        let i = self.index(from);
        if self.nodes[i].endpoint.is_none() {
            return;
        }
        let salt = self.rng.bytes();
        let local = self.nodes[i].local(self.now);
        let entry = self.nodes[i].composer.compose(dest, &msg, local, salt).expect("a valid message");
        let created_at = self.now;
        self.schedule_commit(i, Commit::Entry { entry, message: msg, created_at });
    }

    /// Put bytes on the medium to `to` as if from `from` (an attacker's frame, a replay).
    pub fn inject(&mut self, to: VehicleId, bytes: Vec<u8>) {
        let i = self.index(to);
        self.injected.push((self.now, i, bytes.clone()));
        self.medium_serial += 1;
        self.medium.push(Reverse((self.now, self.medium_serial, i, bytes)));
    }

    /// Crash vehicle `id` now: its endpoint and uncommitted writes are gone; it restarts
    /// from its durable state `down_us` later.
    pub fn crash(&mut self, id: VehicleId, down_us: u64) {
        let i = self.index(id);
        let node = &mut self.nodes[i];
        if node.endpoint.is_none() {
            return;
        }
        node.endpoint = None;
        node.deadline = None;
        self.lost_uncommitted += node.commits.iter().filter(|(_, c)| matches!(c, Commit::Entry { .. })).count() as u64;
        node.commits.clear();
        node.up_at = Some(self.now + down_us);
    }

    fn restart(&mut self, i: usize) {
        let salt = self.rng.bytes();
        let local = self.nodes[i].local(self.now);
        let node = &mut self.nodes[i];
        node.up_at = None;
        node.incarnation += 1;
        node.durable.epoch += 1;
        node.durable.outbox.retain(|k, _| k.stream.class() != StreamClass::Expiring);
        let epoch = node.durable.epoch;
        let setup = EndpointSetup {
            vehicle: node.id,
            epoch,
            peers: self.config.vehicles.clone(),
            config: self.config.delivery.clone(),
            salt,
        };
        node.endpoint = Some(Endpoint::new(setup, self.keyring.clone(), node.durable.restored(), local));
        node.composer = Composer::new(node.id, epoch, self.keyring.clone(), self.config.scout_task_lifetime_us);
        node.deadline = Some(self.now);
    }

    fn apply(&mut self, i: usize, outputs: Vec<Output>) {
        for output in outputs {
            match output {
                Output::Transmit { to, frame } => self.transmit(i, to, &frame),
                Output::Deliver(d) => {
                    let node = &self.nodes[i];
                    self.got.push(GotRecord {
                        receiver: node.id,
                        incarnation: node.incarnation,
                        id: d.id,
                        message: d.message,
                        at: self.now,
                    });
                }
                Output::Persist(p) => self.schedule_commit(i, Commit::Marks(p)),
                Output::Acknowledged { dest, stream, epoch, cumulative } => {
                    self.schedule_commit(i, Commit::DeleteUpTo { dest, stream, epoch, seq: cumulative })
                }
                Output::Expired(key) => self.schedule_commit(i, Commit::Delete(key)),
            }
        }
    }

    fn transmit(&mut self, from: usize, to: VehicleId, frame: &[u8]) {
        let from_id = self.nodes[from].id;
        let m = self.config.medium.clone();
        if self.partitioned(from_id, to) || self.rng.chance(m.loss) {
            self.dropped += 1;
            return;
        }
        let to = self.index(to);
        let copies = if self.rng.chance(m.duplicate) { 2 } else { 1 };
        for _ in 0..copies {
            let mut bytes = frame.to_vec();
            if self.rng.chance(m.corrupt) {
                let at = self.rng.range(0, bytes.len() as u64) as usize;
                bytes[at] ^= 1 << self.rng.range(0, 8);
            }
            let mut at = self.now + self.rng.range(m.delay_min_us, m.delay_max_us + 1);
            if self.rng.chance(m.stall) {
                at += self.rng.range(0, m.stall_max_us + 1);
            }
            self.medium_serial += 1;
            self.medium.push(Reverse((at, self.medium_serial, to, bytes)));
        }
    }

    fn handle(&mut self, i: usize, input: Input<'_>) {
        let local = self.nodes[i].local(self.now);
        let Some(endpoint) = self.nodes[i].endpoint.as_mut() else { return };
        let outputs = endpoint.handle(local, input);
        let next = endpoint.next_deadline(local);
        self.nodes[i].deadline = next.map(|t| t.saturating_sub(self.nodes[i].offset));
        self.apply(i, outputs);
    }

    fn complete(&mut self, i: usize, commit: Commit) {
        let node = &mut self.nodes[i];
        match commit {
            Commit::Entry { entry, message, created_at } => {
                let key = entry.key;
                if key.stream.class() == StreamClass::LatestOnly {
                    node.durable.outbox.retain(|k, _| !(k.dest == key.dest && k.stream == key.stream));
                }
                node.durable.outbox.insert(key, entry.clone());
                let id = MessageId { source: node.id, epoch: key.epoch, stream: key.stream, seq: key.seq };
                self.sent.push(SentRecord { id, dest: key.dest, message, created_at });
                self.handle(i, Input::Queued(entry));
            }
            Commit::Marks(p) => {
                for m in &p.marks {
                    let slot = node.durable.marks.entry((m.source, m.epoch, m.stream)).or_insert(0);
                    *slot = (*slot).max(m.hwm);
                }
                for f in &p.floors {
                    let slot = node.durable.floors.entry(f.source).or_insert(0);
                    *slot = (*slot).max(f.epoch);
                    let floor = *slot;
                    node.durable.marks.retain(|(s, e, _), _| *s != f.source || *e >= floor);
                }
                self.handle(i, Input::Durable(p.token));
            }
            Commit::DeleteUpTo { dest, stream, epoch, seq } => {
                node.durable
                    .outbox
                    .retain(|k, _| !(k.dest == dest && k.stream == stream && k.epoch == epoch && k.seq <= seq));
            }
            Commit::Delete(key) => {
                node.durable.outbox.remove(&key);
            }
        }
    }

    fn deadline(&self, i: usize) -> Option<u64> {
        self.nodes[i].deadline
    }

    /// The next time anything happens, if anything will.
    fn next_event(&self) -> Option<u64> {
        let mut next = self.medium.peek().map(|Reverse((t, ..))| *t);
        for (i, node) in self.nodes.iter().enumerate() {
            let candidates = [node.commits.front().map(|(t, _)| *t), node.up_at, self.deadline(i)];
            for t in candidates.into_iter().flatten() {
                next = Some(next.map_or(t, |n: u64| n.min(t)));
            }
        }
        next
    }

    /// Run every event up to and including `until` (the clock then reads `until`).
    pub fn run_until(&mut self, until: u64) {
        while let Some(t) = self.next_event() {
            if t > until {
                break;
            }
            self.now = self.now.max(t);
            self.step();
        }
        self.now = self.now.max(until);
    }

    fn step(&mut self) {
        let now = self.now;
        for i in 0..self.nodes.len() {
            if self.nodes[i].up_at.is_some_and(|t| t <= now) {
                self.restart(i);
            }
            while self.nodes[i].commits.front().is_some_and(|(t, _)| *t <= now) {
                let (_, commit) = self.nodes[i].commits.pop_front().expect("a commit");
                self.complete(i, commit);
            }
        }
        while self.medium.peek().is_some_and(|Reverse((t, ..))| *t <= now) {
            let Reverse((_, _, to, bytes)) = self.medium.pop().expect("a frame");
            self.handle(to, Input::Received(&bytes));
        }
        for i in 0..self.nodes.len() {
            if self.deadline(i).is_some_and(|t| t <= now) {
                self.handle(i, Input::Tick);
                let after = self.deadline(i);
                assert!(after.is_none_or(|t| t > now), "vehicle {i} still due at {now} after a tick: {after:?}");
            }
        }
    }

    /// The bandwidth-capped variant of a delivery config.
    pub fn capped(mut delivery: DeliveryConfig, bytes_per_s: u64) -> DeliveryConfig {
        delivery.bandwidth = Some(Bandwidth { bytes_per_s, burst_bytes: 2_000 });
        delivery
    }
}
