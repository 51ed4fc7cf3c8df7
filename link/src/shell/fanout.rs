//! Deliveries to the vehicle's subscribers, and the replay every new subscriber starts with.
//!
//! Each subscriber has a queue of its own (nothing is lost to a slow one). Every never-drop
//! message delivered (those journaled by earlier runs of the process, then this run's) is
//! kept and replayed, in order per (source, epoch, stream), to each new subscriber before
//! what arrives live: a restarted actor or process is told again everything it had been
//! told, and applies each message once by its identity
//! ([`DeliveryId`](glide_runtime::link::DeliveryId)). The replay is bounded like the
//! store's journal: past the limit the oldest map evidence goes, victims stay.

use glide_messages::encode_frame;
use glide_runtime::link::{Delivery, DeliveryId, Subscription};
use tokio::sync::mpsc;

use crate::delivery::Delivered;
use crate::identity::MessageId;
use crate::store::JournalBook;
use crate::stream::StreamClass;

/// The subscribers and the replay.
#[derive(Debug)]
pub(super) struct Fanout {
    replay: Vec<(MessageId, Delivery)>,
    book: JournalBook,
    subscribers: Vec<mpsc::UnboundedSender<Delivery>>,
}

/// The runtime's view of a delivered message.
pub(super) fn delivery(d: &Delivered) -> Delivery {
    let id = DeliveryId { epoch: d.id.epoch, stream: d.id.stream.code(), seq: d.id.seq };
    Delivery { from: d.id.source, message: d.message.clone(), id: Some(id) }
}

impl Fanout {
    /// No subscriber yet; the replay starts with `journal` (what earlier runs were told).
    pub(super) fn new(journal: &[Delivered], limit_bytes: u64) -> Fanout {
        let mut fanout = Fanout { replay: Vec::new(), book: JournalBook::new(limit_bytes), subscribers: Vec::new() };
        for d in journal {
            fanout.keep(d);
        }
        fanout
    }

    fn keep(&mut self, d: &Delivered) {
        if d.id.stream.class() != StreamClass::NeverDrop {
            return;
        }
        let len = encode_frame(&d.message).map_or(0, |f| f.len() as u64);
        let evicted = self.book.insert(d.id, len);
        if !evicted.is_empty() {
            self.replay.retain(|(id, _)| !evicted.contains(id));
        }
        self.replay.push((d.id, delivery(d)));
    }

    /// A new subscriber: the replay, then every delivery from now on.
    pub(super) fn subscribe(&mut self) -> Subscription {
        let (tx, rx) = mpsc::unbounded_channel();
        for (_, d) in &self.replay {
            let _ = tx.send(d.clone());
        }
        self.subscribers.push(tx);
        Subscription::from_queue(rx)
    }

    /// Hand `d` to every subscriber (forgetting those that are gone) and keep it for the
    /// replay if it is never-drop.
    pub(super) fn deliver(&mut self, d: &Delivered) {
        self.keep(d);
        let delivery = delivery(d);
        self.subscribers.retain(|tx| tx.send(delivery.clone()).is_ok());
    }

    /// Messages kept for the replay.
    pub(super) fn replay_len(&self) -> usize {
        self.replay.len()
    }

    /// Drop every subscriber's queue: their subscriptions end.
    pub(super) fn close(&mut self) {
        self.subscribers.clear();
    }
}
