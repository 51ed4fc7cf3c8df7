//! Everything one endpoint keeps about one peer, and its sending side: which frames go
//! now, in which order, and when a control frame is due.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use glide_messages::{VehicleId, WireMessage};

use crate::frame::{Ack, ControlHeader, RejectNotice, SyncBlock, MAX_ACKS, MAX_NOTICES, SALT_LEN};
use crate::identity::{EntryKey, Expiry, MessageId};
use crate::key::Keyring;
use crate::seal::seal_control;
use crate::stream::Stream;

use super::backoff::RttEstimator;
use super::bucket::TokenBucket;
use super::clock::PeerClock;
use super::counters::Counters;
use super::incoming::InStream;
use super::outgoing::OutStream;
use super::{DeliveryConfig, Output};

/// An expiring message waiting for the peer's clock to be bounded.
#[derive(Debug, Clone)]
pub(super) struct Held {
    pub(super) id: MessageId,
    pub(super) expiry: Expiry,
    pub(super) message: WireMessage,
    /// Our time when it arrived.
    pub(super) received_us: u64,
}

/// The state of one peer.
#[derive(Debug)]
pub(super) struct Peer {
    pub(super) id: VehicleId,
    pub(super) out: BTreeMap<Stream, OutStream>,
    pub(super) incoming: BTreeMap<(u32, Stream), InStream>,
    /// Latest-only and expiring streams: the newest (epoch, seq) taken.
    pub(super) newest: BTreeMap<Stream, (u32, u64)>,
    /// The peer's floor: its frames of older epochs are replays.
    pub(super) floor: u32,
    pub(super) clock: PeerClock,
    pub(super) rtt: RttEstimator,
    bucket: Option<TokenBucket>,
    /// Frame length the bucket held back in the last service, if any.
    blocked_on: Option<usize>,
    /// Incoming states whose acknowledgement is to be sent.
    pub(super) dirty: BTreeSet<(u32, Stream)>,
    pub(super) notices: Vec<RejectNotice>,
    /// The peer asked for a sync block.
    pub(super) echo_owed: bool,
    last_echo_request_us: Option<u64>,
    next_keepalive_us: u64,
    pub(super) last_heard_us: Option<u64>,
    pub(super) held: Vec<Held>,
}

impl Peer {
    pub(super) fn new(id: VehicleId, config: &DeliveryConfig, now_us: u64) -> Self {
        Self {
            id,
            out: Stream::ALL.into_iter().map(|s| (s, OutStream::new(s))).collect(),
            incoming: BTreeMap::new(),
            newest: BTreeMap::new(),
            floor: 0,
            clock: PeerClock::default(),
            rtt: RttEstimator::new(config.initial_rto_us, config.min_rto_us, config.max_rto_us),
            bucket: config.bandwidth.map(|b| TokenBucket::new(b, now_us)),
            blocked_on: None,
            dirty: BTreeSet::new(),
            notices: Vec::new(),
            echo_owed: false,
            last_echo_request_us: None,
            next_keepalive_us: now_us,
            last_heard_us: None,
            held: Vec::new(),
        }
    }

    /// An authenticated frame arrived from the peer: after a silence, everything in flight
    /// to it goes again at once, in priority order. What was sent into the silence is most
    /// likely lost however recently it went (a transport coming back may carry frames
    /// before the peer's routes are known), and a copy that did arrive costs a duplicate.
    /// At the first contact only what went out longer than a round trip ago goes again.
    pub(super) fn heard(&mut self, now_us: u64, silence_us: u64) {
        if self.last_heard_us.is_none_or(|t| now_us.saturating_sub(t) > silence_us) {
            let min_age = if self.last_heard_us.is_some() { 0 } else { self.rtt.srtt_us() };
            for q in self.out.values_mut() {
                q.reset_backoff(now_us, min_age, &self.rtt);
            }
        }
        self.last_heard_us = Some(now_us);
    }

    /// Queue a rejection notice for the peer (dropped beyond what one frame carries).
    pub(super) fn notify(&mut self, notice: RejectNotice) {
        if self.notices.len() < MAX_NOTICES {
            self.notices.push(notice);
        }
    }

    /// The oldest of our boot epochs with entries queued for this peer.
    fn floor_to_announce(&self, our_epoch: u32) -> u32 {
        self.out.values().filter_map(OutStream::oldest_epoch).min().unwrap_or(our_epoch).min(our_epoch)
    }

    /// Whether an expiring message waits for this peer's clock.
    fn needs_echo(&self) -> bool {
        !self.held.is_empty()
    }

    /// Send what is due to this peer: expiries, resends and first sends in priority order
    /// within the window and the bandwidth cap, then a control frame if one is due.
    pub(super) fn service(&mut self, ctx: &mut ServiceCtx<'_>) {
        let now = ctx.now_us;
        if let Some(q) = self.out.get_mut(&Stream::ScoutTask) {
            for (epoch, seq) in q.expire(now) {
                ctx.counters.expired_unsent += 1;
                ctx.out.push(Output::Expired(EntryKey { dest: self.id, stream: Stream::ScoutTask, epoch, seq }));
            }
        }
        self.blocked_on = None;
        'streams: for stream in Stream::by_priority() {
            let Some(q) = self.out.get_mut(&stream) else { continue };
            let mut pending = q.due(now);
            pending.reverse();
            loop {
                let key = match pending.pop() {
                    Some(key) => key,
                    None => match q.next_new(ctx.config.window) {
                        Some(key) => key,
                        None => break,
                    },
                };
                let Some(frame) = q.frame(key).cloned() else { continue };
                if let Some(bucket) = &mut self.bucket {
                    if !bucket.try_take(now, frame.len()) {
                        self.blocked_on = Some(frame.len());
                        break 'streams;
                    }
                }
                if q.mark_sent(key, now, &self.rtt) {
                    ctx.counters.frames_resent += 1;
                } else {
                    ctx.counters.frames_sent += 1;
                }
                ctx.counters.bytes_sent += frame.len() as u64;
                ctx.out.push(Output::Transmit { to: self.id, frame });
            }
        }
        self.send_control(ctx);
    }

    fn send_control(&mut self, ctx: &mut ServiceCtx<'_>) {
        let now = ctx.now_us;
        let keepalive = now >= self.next_keepalive_us;
        let request_echo =
            self.needs_echo() && self.last_echo_request_us.is_none_or(|t| now.saturating_sub(t) >= self.rtt.rto_us());
        if !(keepalive || request_echo || self.echo_owed || !self.dirty.is_empty() || !self.notices.is_empty()) {
            return;
        }
        let mut acks: Vec<Ack> = Vec::new();
        for (epoch, stream) in std::mem::take(&mut self.dirty) {
            if let Some(st) = self.incoming.get(&(epoch, stream)) {
                acks.push(st.ack(stream, epoch));
            }
        }
        if keepalive {
            // Re-advertise every state, so a lost acknowledgement costs one keepalive.
            for ((epoch, stream), st) in self.incoming.iter().rev() {
                if acks.len() >= MAX_ACKS {
                    break;
                }
                if st.committed > 0 && !acks.iter().any(|a| a.stream == *stream && a.epoch == *epoch) {
                    acks.push(st.ack(*stream, *epoch));
                }
            }
        }
        acks.truncate(MAX_ACKS);
        let sync = (keepalive || request_echo || self.echo_owed)
            .then(|| SyncBlock { now_us: now, echo: self.clock.echo(now) });
        *ctx.serial += 1;
        let header = ControlHeader {
            key_id: ctx.keyring.sealing_id(),
            source: ctx.me,
            dest: self.id,
            epoch: ctx.epoch,
            serial: *ctx.serial,
            salt: ctx.salt,
            floor_epoch: self.floor_to_announce(ctx.epoch),
            echo_request: request_echo,
            sync,
            acks,
            notices: std::mem::take(&mut self.notices),
        };
        let frame: Arc<[u8]> = Arc::from(seal_control(ctx.keyring, &header));
        if let Some(bucket) = &mut self.bucket {
            bucket.force_take(now, frame.len());
        }
        if request_echo {
            self.last_echo_request_us = Some(now);
        }
        self.echo_owed = false;
        self.next_keepalive_us = now.saturating_add(ctx.config.keepalive_us);
        ctx.counters.control_sent += 1;
        ctx.counters.bytes_sent += frame.len() as u64;
        ctx.out.push(Output::Transmit { to: self.id, frame });
    }

    /// When this peer next needs a service.
    pub(super) fn deadline(&self, now_us: u64, config: &DeliveryConfig) -> Option<u64> {
        let mut candidates = vec![self.next_keepalive_us];
        for q in self.out.values() {
            candidates.extend(q.deadline(now_us, config.window));
        }
        for held in &self.held {
            candidates.push(held.received_us.saturating_add(held.expiry.lifetime_us));
        }
        if self.needs_echo() {
            candidates.push(self.last_echo_request_us.map_or(now_us, |t| t.saturating_add(self.rtt.rto_us())));
        }
        let ready = match (&self.bucket, self.blocked_on) {
            (Some(bucket), Some(len)) => bucket.ready_at(len),
            _ => 0,
        };
        candidates.into_iter().map(|t| if t <= now_us { t.max(ready) } else { t }).min()
    }
}

/// What a peer's service needs from its endpoint.
pub(super) struct ServiceCtx<'a> {
    pub(super) now_us: u64,
    pub(super) me: VehicleId,
    pub(super) epoch: u32,
    pub(super) keyring: &'a Keyring,
    pub(super) salt: [u8; SALT_LEN],
    pub(super) serial: &'a mut u64,
    pub(super) config: &'a DeliveryConfig,
    pub(super) counters: &'a mut Counters,
    pub(super) out: &'a mut Vec<Output>,
}
