//! The endpoint: one vehicle's side of the link, stepped by [`Endpoint::handle`].

use std::collections::BTreeMap;

use glide_messages::{decode_frame, VehicleId, WireMessage};

use crate::frame::{parse, ControlFrame, DataFrame, DataHeader, Frame, RejectNotice, SALT_LEN};
use crate::identity::{Expiry, MessageId};
use crate::key::Keyring;
use crate::reject::RejectReason;
use crate::seal::{open_control, open_data, OpenError};
use crate::stream::{Stream, StreamClass};

use super::counters::Counters;
use super::incoming::{Admit, InStream, Slot};
use super::peer::{Held, Peer, ServiceCtx};
use super::{Delivered, DeliveryConfig, Floor, Input, Mark, Output, Persist, Restored};

/// Who an endpoint is and whom it talks to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EndpointSetup {
    /// This vehicle.
    pub vehicle: VehicleId,
    /// This boot's epoch (the outbox's counter).
    pub epoch: u32,
    /// The fleet's other vehicles.
    pub peers: Vec<VehicleId>,
    /// The protocol's tunables.
    pub config: DeliveryConfig,
    /// Random bytes drawn once per boot: the salt of this boot's control frames.
    pub salt: [u8; SALT_LEN],
}

/// A commit the endpoint is waiting for, and what depends on it.
#[derive(Debug, Default)]
struct Batch {
    marks: BTreeMap<(VehicleId, u32, Stream), u64>,
    floors: BTreeMap<VehicleId, u32>,
    /// Expiring messages delivered once their mark is durable (at most once).
    deliveries: Vec<(MessageId, Expiry, WireMessage)>,
}

impl Batch {
    fn is_empty(&self) -> bool {
        self.marks.is_empty() && self.floors.is_empty() && self.deliveries.is_empty()
    }

    fn mark(&mut self, source: VehicleId, epoch: u32, stream: Stream, hwm: u64) {
        let slot = self.marks.entry((source, epoch, stream)).or_insert(hwm);
        *slot = (*slot).max(hwm);
    }
}

/// What a receive step writes to besides the peer.
struct Sink<'a> {
    now_us: u64,
    counters: &'a mut Counters,
    batch: &'a mut Batch,
    out: &'a mut Vec<Output>,
    config: &'a DeliveryConfig,
}

impl Sink<'_> {
    fn reject(&mut self, reason: RejectReason) {
        self.counters.rejected.add(reason);
    }

    fn deliver(&mut self, id: MessageId, message: WireMessage) {
        self.counters.delivered += 1;
        self.out.push(Output::Deliver(Delivered { id, message }));
    }
}

/// One vehicle's side of the link to all its peers (see the [module](super) docs).
#[derive(Debug)]
pub struct Endpoint {
    me: VehicleId,
    epoch: u32,
    keyring: Keyring,
    config: DeliveryConfig,
    salt: [u8; SALT_LEN],
    serial: u64,
    peers: BTreeMap<VehicleId, Peer>,
    batch: Batch,
    next_token: u64,
    pending: BTreeMap<u64, Batch>,
    counters: Counters,
}

impl Endpoint {
    /// An endpoint at `now_us`, resuming from what the durable store held.
    pub fn new(setup: EndpointSetup, keyring: Keyring, restored: Restored, now_us: u64) -> Endpoint {
        let peers = setup
            .peers
            .iter()
            .filter(|p| **p != setup.vehicle)
            .map(|p| (*p, Peer::new(*p, &setup.config, now_us)))
            .collect();
        let mut endpoint = Endpoint {
            me: setup.vehicle,
            epoch: setup.epoch,
            keyring,
            config: setup.config,
            salt: setup.salt,
            serial: 0,
            peers,
            batch: Batch::default(),
            next_token: 0,
            pending: BTreeMap::new(),
            counters: Counters::default(),
        };
        endpoint.restore(restored);
        endpoint
    }

    fn restore(&mut self, restored: Restored) {
        for floor in restored.floors {
            if let Some(peer) = self.peers.get_mut(&floor.source) {
                peer.floor = peer.floor.max(floor.epoch);
            }
        }
        for mark in restored.marks {
            let Some(peer) = self.peers.get_mut(&mark.source) else { continue };
            if mark.epoch < peer.floor {
                continue;
            }
            peer.incoming.insert((mark.epoch, mark.stream), InStream::restored(mark.hwm));
            if mark.stream.class() != StreamClass::NeverDrop {
                let newest = peer.newest.entry(mark.stream).or_insert((mark.epoch, mark.hwm));
                *newest = (*newest).max((mark.epoch, mark.hwm));
            }
        }
        for entry in restored.outbox {
            if let Some(peer) = self.peers.get_mut(&entry.key.dest) {
                if let Some(q) = peer.out.get_mut(&entry.key.stream) {
                    q.insert(entry);
                }
            }
        }
    }

    /// This vehicle.
    pub fn vehicle(&self) -> VehicleId {
        self.me
    }

    /// This boot's epoch.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// What the endpoint has done so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Entries queued for `peer` in `stream`, in flight or not.
    pub fn queued(&self, peer: VehicleId, stream: Stream) -> usize {
        self.peers.get(&peer).and_then(|p| p.out.get(&stream)).map_or(0, |q| q.len())
    }

    /// When `peer` was last heard from (an authenticated frame), on this vehicle's clock.
    pub fn last_heard(&self, peer: VehicleId) -> Option<u64> {
        self.peers.get(&peer).and_then(|p| p.last_heard_us)
    }

    /// When the endpoint next has something to do if no input arrives: call
    /// [`Endpoint::handle`] with [`Input::Tick`] then. Right after a step this is later
    /// than `now_us`.
    pub fn next_deadline(&self, now_us: u64) -> Option<u64> {
        self.peers.values().filter_map(|p| p.deadline(now_us, &self.config)).min()
    }

    /// One step: take `input` at `now_us` (this vehicle's monotonic clock, microseconds)
    /// and return what to do.
    pub fn handle(&mut self, now_us: u64, input: Input<'_>) -> Vec<Output> {
        let mut out = Vec::new();
        match input {
            Input::Received(bytes) => self.on_bytes(now_us, bytes, &mut out),
            Input::Queued(entry) => {
                if let Some(q) = self.peers.get_mut(&entry.key.dest).and_then(|p| p.out.get_mut(&entry.key.stream)) {
                    q.insert(entry);
                }
            }
            Input::Withdrawn(key) => {
                if let Some(q) = self.peers.get_mut(&key.dest).and_then(|p| p.out.get_mut(&key.stream)) {
                    q.remove(key.epoch, key.seq);
                }
            }
            Input::Durable(token) => self.on_durable(now_us, token, &mut out),
            Input::Tick => {}
        }
        self.service(now_us, &mut out);
        self.flush_batch(&mut out);
        out
    }

    fn service(&mut self, now_us: u64, out: &mut Vec<Output>) {
        for peer in self.peers.values_mut() {
            let held = std::mem::take(&mut peer.held);
            let mut sink =
                Sink { now_us, counters: &mut self.counters, batch: &mut self.batch, out, config: &self.config };
            for h in held {
                settle_expiring(peer, h, &mut sink);
            }
            let mut ctx = ServiceCtx {
                now_us,
                me: self.me,
                epoch: self.epoch,
                keyring: &self.keyring,
                salt: self.salt,
                serial: &mut self.serial,
                config: &self.config,
                counters: &mut self.counters,
                out,
            };
            peer.service(&mut ctx);
        }
    }

    fn flush_batch(&mut self, out: &mut Vec<Output>) {
        if self.batch.is_empty() {
            return;
        }
        let batch = std::mem::take(&mut self.batch);
        self.next_token += 1;
        let marks =
            batch.marks.iter().map(|(&(source, epoch, stream), &hwm)| Mark { source, epoch, stream, hwm }).collect();
        let floors = batch.floors.iter().map(|(&source, &epoch)| Floor { source, epoch }).collect();
        out.push(Output::Persist(Persist { token: self.next_token, marks, floors }));
        self.pending.insert(self.next_token, batch);
    }

    fn on_durable(&mut self, now_us: u64, token: u64, out: &mut Vec<Output>) {
        while let Some(entry) = self.pending.first_entry() {
            if *entry.key() > token {
                break;
            }
            let batch = entry.remove();
            for ((source, epoch, stream), hwm) in batch.marks {
                if let Some(peer) = self.peers.get_mut(&source) {
                    if let Some(st) = peer.incoming.get_mut(&(epoch, stream)) {
                        st.commit(hwm);
                        peer.dirty.insert((epoch, stream));
                    }
                }
            }
            for (id, expiry, message) in batch.deliveries {
                let fresh = self
                    .peers
                    .get(&id.source)
                    .and_then(|p| p.clock.age_upper_bound(id.epoch, expiry.created_us, now_us))
                    .is_some_and(|age| age < expiry.lifetime_us);
                if fresh {
                    self.counters.delivered += 1;
                    out.push(Output::Deliver(Delivered { id, message }));
                } else {
                    self.counters.rejected.add(RejectReason::Expired);
                }
            }
        }
    }

    fn on_bytes(&mut self, now_us: u64, bytes: &[u8], out: &mut Vec<Output>) {
        self.counters.frames_received += 1;
        let frame = match parse(bytes) {
            Ok(frame) => frame,
            Err(_) => return self.counters.rejected.add(RejectReason::Malformed),
        };
        let prefix = frame.prefix();
        if prefix.dest != self.me {
            return self.counters.rejected.add(RejectReason::Misaddressed);
        }
        if !self.peers.contains_key(&prefix.source) {
            return self.counters.rejected.add(RejectReason::UnknownSource);
        }
        match frame {
            Frame::Data(data) => self.on_data(now_us, &data, out),
            Frame::Control(control) => self.on_control(now_us, &control, out),
        }
    }

    fn open_error(&mut self, err: OpenError) {
        let reason = match err {
            OpenError::UnknownKey(_) => RejectReason::UnknownKey,
            OpenError::Unauthenticated => RejectReason::Unauthenticated,
        };
        self.counters.rejected.add(reason);
    }

    fn on_data(&mut self, now_us: u64, data: &DataFrame<'_>, out: &mut Vec<Output>) {
        let plaintext = match open_data(&self.keyring, data) {
            Ok(p) => p,
            Err(e) => return self.open_error(e),
        };
        let h = data.header;
        let Some(peer) = self.peers.get_mut(&h.source) else { return };
        let mut sink = Sink { now_us, counters: &mut self.counters, batch: &mut self.batch, out, config: &self.config };
        peer.heard(now_us, sink.config.peer_silence_us);
        if h.epoch < peer.floor {
            return sink.reject(RejectReason::StaleEpoch);
        }
        let message = decode_frame(&plaintext).ok().filter(|m| h.stream.carries(m.kind()));
        match h.stream.class() {
            StreamClass::NeverDrop => receive_ordered(peer, &h, message, &mut sink),
            StreamClass::LatestOnly => receive_latest(peer, &h, message, &mut sink),
            StreamClass::Expiring => receive_expiring(peer, &h, message, &mut sink),
        }
    }

    fn on_control(&mut self, now_us: u64, control: &ControlFrame<'_>, out: &mut Vec<Output>) {
        if let Err(e) = open_control(&self.keyring, control) {
            return self.open_error(e);
        }
        let h = &control.header;
        let Some(peer) = self.peers.get_mut(&h.source) else { return };
        peer.heard(now_us, self.config.peer_silence_us);
        if let Some(sync) = &h.sync {
            peer.clock.observe(self.epoch, h.epoch, sync, now_us);
        }
        peer.echo_owed |= h.echo_request;
        if h.floor_epoch > peer.floor {
            peer.floor = h.floor_epoch;
            let floor = peer.floor;
            peer.incoming.retain(|(epoch, _), _| *epoch >= floor);
            self.batch.floors.insert(peer.id, floor);
        }
        for ack in &h.acks {
            let Some(q) = peer.out.get_mut(&ack.stream) else { continue };
            let outcome = q.ack(ack, now_us, &peer.rtt);
            for rtt in outcome.rtt_samples {
                peer.rtt.sample(rtt);
            }
            if outcome.removed > 0 {
                self.counters.acknowledged += outcome.removed as u64;
                out.push(Output::Acknowledged {
                    dest: peer.id,
                    stream: ack.stream,
                    epoch: ack.epoch,
                    cumulative: ack.cumulative,
                });
            }
        }
        for notice in &h.notices {
            self.counters.rejected_by_peers.add(notice.reason);
        }
    }
}

fn notice(h: &DataHeader, reason: RejectReason) -> RejectNotice {
    RejectNotice { stream: h.stream, epoch: h.epoch, seq: h.seq, reason }
}

/// A never-drop stream: buffer, then deliver in order.
fn receive_ordered(peer: &mut Peer, h: &DataHeader, message: Option<WireMessage>, sink: &mut Sink<'_>) {
    let st = peer.incoming.entry((h.epoch, h.stream)).or_default();
    let undecodable = message.is_none();
    let slot = message.map_or(Slot::Rejected, Slot::Message);
    match st.admit(h.seq, slot, sink.config.reorder_limit) {
        Admit::Duplicate => {
            sink.reject(RejectReason::Duplicate);
            if h.seq <= st.committed {
                peer.dirty.insert((h.epoch, h.stream));
            }
            return;
        }
        Admit::Overrun => return sink.reject(RejectReason::Overrun),
        Admit::Accepted => {}
    }
    let drained = st.drain();
    let hwm = st.hwm;
    if undecodable {
        sink.reject(RejectReason::Undecodable);
        peer.notify(notice(h, RejectReason::Undecodable));
    }
    if drained.is_empty() {
        // Out of order: say so at once (a selective acknowledgement).
        peer.dirty.insert((h.epoch, h.stream));
        return;
    }
    for (seq, slot) in drained {
        if let Slot::Message(message) = slot {
            let id = MessageId { source: h.source, epoch: h.epoch, stream: h.stream, seq };
            sink.deliver(id, message);
        }
    }
    sink.batch.mark(h.source, h.epoch, h.stream, hwm);
}

/// Latest-only and expiring streams: is (epoch, seq) older than or equal to the newest
/// taken? If so it is refused and acknowledged.
fn refuse_if_not_newer(peer: &mut Peer, h: &DataHeader, sink: &mut Sink<'_>) -> bool {
    let newest = peer.newest.get(&h.stream).copied().unwrap_or((0, 0));
    let key = (h.epoch, h.seq);
    if key > newest {
        return false;
    }
    sink.reject(if key == newest { RejectReason::Duplicate } else { RejectReason::Superseded });
    let st = peer.incoming.entry((h.epoch, h.stream)).or_default();
    if h.seq > st.hwm {
        st.hwm = h.seq;
        sink.batch.mark(h.source, h.epoch, h.stream, h.seq);
    } else if h.seq <= st.committed {
        peer.dirty.insert((h.epoch, h.stream));
    }
    true
}

/// Take (epoch, seq) as the newest of its stream and store the mark.
fn take_newest(peer: &mut Peer, id: MessageId, sink: &mut Sink<'_>) {
    let key = (id.epoch, id.seq);
    let newest = peer.newest.entry(id.stream).or_insert(key);
    *newest = (*newest).max(key);
    let st = peer.incoming.entry((id.epoch, id.stream)).or_default();
    st.hwm = st.hwm.max(id.seq);
    sink.batch.mark(id.source, id.epoch, id.stream, st.hwm);
}

/// A latest-only stream: deliver if newer than everything delivered.
fn receive_latest(peer: &mut Peer, h: &DataHeader, message: Option<WireMessage>, sink: &mut Sink<'_>) {
    if refuse_if_not_newer(peer, h, sink) {
        return;
    }
    let id = h.message_id();
    take_newest(peer, id, sink);
    match message {
        Some(message) => sink.deliver(id, message),
        None => {
            sink.reject(RejectReason::Undecodable);
            peer.notify(notice(h, RejectReason::Undecodable));
        }
    }
}

/// The expiring stream: deliver at most once, and only while provably fresh.
fn receive_expiring(peer: &mut Peer, h: &DataHeader, message: Option<WireMessage>, sink: &mut Sink<'_>) {
    if refuse_if_not_newer(peer, h, sink) {
        return;
    }
    let id = h.message_id();
    if peer.held.iter().any(|held| held.id == id) {
        return sink.reject(RejectReason::Duplicate);
    }
    let (Some(message), Some(expiry)) = (message, h.expiry) else {
        sink.reject(RejectReason::Undecodable);
        peer.notify(notice(h, RejectReason::Undecodable));
        return take_newest(peer, id, sink);
    };
    settle_expiring(peer, Held { id, expiry, message, received_us: sink.now_us }, sink);
}

/// Decide an expiring message: superseded, expired, held for a clock bound, or taken (and
/// delivered once its mark is durable).
fn settle_expiring(peer: &mut Peer, held: Held, sink: &mut Sink<'_>) {
    let id = held.id;
    if peer.newest.get(&id.stream).is_some_and(|n| (id.epoch, id.seq) <= *n) {
        return sink.reject(RejectReason::Superseded);
    }
    let now = sink.now_us;
    let lifetime = held.expiry.lifetime_us;
    let expired = match peer.clock.age_upper_bound(id.epoch, held.expiry.created_us, now) {
        Some(age) => age >= lifetime,
        None if now.saturating_sub(held.received_us) >= lifetime => true,
        None => {
            if peer.held.len() >= sink.config.held_limit {
                peer.held.remove(0);
                sink.reject(RejectReason::Overrun);
            }
            peer.held.push(held);
            return;
        }
    };
    take_newest(peer, id, sink);
    if expired {
        sink.reject(RejectReason::Expired);
        peer.notify(RejectNotice { stream: id.stream, epoch: id.epoch, seq: id.seq, reason: RejectReason::Expired });
    } else {
        sink.batch.deliveries.push((id, held.expiry, held.message));
    }
}
