//! Stable actor addresses that survive restarts.
//!
//! ractor's `ActorRef` names one incarnation: when it fails, the reference goes stale and
//! its mailbox is dropped. A [`Handle<M>`] names the *child* instead. It points at a shared
//! slot that the supervisor re-attaches to each new incarnation, so peers keep one handle
//! for the life of the tree.
//!
//! Delivery contract of [`Handle::send`]:
//! * `Ok(())`: the message was put in the running incarnation's mailbox, or, while the child
//!   is (re)starting, in the slot's bounded buffer, which is flushed, in order and before
//!   anything sent later, into the next incarnation as soon as it has started.
//! * `Err(SendError::Full(msg))`: restarting and the buffer is full; the message comes back.
//! * `Err(SendError::Stopped(msg))`: the child is not coming back (temporary, stopped,
//!   escalated, tree shut down); the message comes back.
//!
//! Messages that were accepted by an incarnation that then died before taking them are
//! counted as *lost* (`glide status`), as are buffered messages when the child ends for good.
//! Messages accepted and not yet taken (in the restart buffer or the running incarnation's
//! mailbox) are the child's *mailbox depth* (`glide status`); the message a handler is busy
//! with has been taken and is not part of it.
//!
//! Both counts are exact for actors reached only through handles. Messages an actor sends to
//! itself with ractor's timers (`send_interval` on `myself`) or that reach it through a bare
//! `ActorRef` are taken without passing the handle; the wrapper cannot tell them apart, so
//! it counts a take only while a handle message is outstanding. Such a take, made while
//! handle messages wait, hides one of them until the mailbox next runs dry of handle
//! messages: for such actors both counts are lower bounds, and the depth reads 0 whenever
//! no handle message waits. Callers that need to know use [`Handle::call`], whose reply
//! (or its absence within the timeout) is the receipt.

use std::collections::VecDeque;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use ractor::{ActorCell, ActorRef, Message, MessagingErr, RpcReplyPort};

/// Why [`Handle::send`] refused a message (it is returned inside).
pub enum SendError<M> {
    /// The child is restarting and the restart buffer is full.
    Full(M),
    /// The child has ended and will not be restarted.
    Stopped(M),
}

impl<M> SendError<M> {
    /// The refused message.
    pub fn into_inner(self) -> M {
        match self {
            SendError::Full(m) | SendError::Stopped(m) => m,
        }
    }
}

impl<M> fmt::Debug for SendError<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl<M> fmt::Display for SendError<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SendError::Full(_) => f.write_str("actor is restarting and its restart buffer is full"),
            SendError::Stopped(_) => f.write_str("actor has stopped and will not restart"),
        }
    }
}

impl<M> std::error::Error for SendError<M> {}

/// Why [`Handle::call`] got no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CallError {
    /// The request was refused: restarting with a full buffer.
    #[error("actor is restarting and its restart buffer is full")]
    Full,
    /// The request was refused: the actor has stopped for good.
    #[error("actor has stopped and will not restart")]
    Stopped,
    /// The request was accepted but the reply port was dropped unanswered (the incarnation
    /// died with it in its mailbox, or the handler did not reply).
    #[error("actor dropped the request without replying")]
    Dropped,
    /// No reply within the timeout.
    #[error("no reply within {0:?}")]
    Timeout(Duration),
}

/// Per-incarnation counters, shared by the slot (accepted) and the incarnation's wrapper
/// (taken).
///
/// The slot counts a message as accepted *before* casting it (and takes the count back when
/// the cast fails), so the wrapper never takes a handle message that is not counted yet;
/// the wrapper counts a take only while `taken < accepted` (see [`Counters::take`]), so
/// `taken` never passes `accepted` and messages sent around the handle do not hide a later
/// backlog for good.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    accepted: AtomicU64,
    taken: AtomicU64,
}

impl Counters {
    /// Count one message as accepted, ahead of the cast that delivers it.
    fn accept(&self) {
        self.accepted.fetch_add(1, Ordering::AcqRel);
    }

    /// Take back an [`Counters::accept`] whose cast failed.
    fn unaccept(&self) {
        self.accepted.fetch_sub(1, Ordering::AcqRel);
    }

    /// The wrapper took a message from the mailbox. Counted only while a handle message is
    /// outstanding: a take beyond that was of a message that did not pass the handle.
    pub(crate) fn take(&self) {
        let accepted = self.accepted.load(Ordering::Acquire);
        let _ = self.taken.fetch_update(Ordering::AcqRel, Ordering::Acquire, |t| (t < accepted).then_some(t + 1));
    }

    /// Accepted and not taken yet: the mailbox depth while attached, the messages lost when
    /// the incarnation died.
    fn unprocessed(&self) -> u64 {
        self.accepted.load(Ordering::Acquire).saturating_sub(self.taken.load(Ordering::Acquire))
    }
}

enum Phase<M> {
    /// Casting into this incarnation.
    Attached(ActorRef<M>, Arc<Counters>),
    /// Starting or restarting: buffering.
    Detached,
    /// Ended for good: refusing.
    Closed,
}

struct SlotInner<M> {
    phase: Phase<M>,
    buffer: VecDeque<M>,
    lost: u64,
    refused: u64,
    /// Whether sends buffer while detached (false for temporary children, which never
    /// come back).
    buffers: bool,
}

/// The shared place a [`Handle`] resolves through; one per child of a tree.
pub(crate) struct Slot<M> {
    path: String,
    capacity: usize,
    inner: Mutex<SlotInner<M>>,
}

impl<M: Message> Slot<M> {
    pub(crate) fn new(path: String, capacity: usize, buffers: bool) -> Arc<Self> {
        Arc::new(Self {
            path,
            capacity,
            inner: Mutex::new(SlotInner {
                phase: Phase::Detached,
                buffer: VecDeque::new(),
                lost: 0,
                refused: 0,
                buffers,
            }),
        })
    }

    fn lock(&self) -> MutexGuard<'_, SlotInner<M>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Point the slot at a freshly started incarnation and flush the buffer into it, in
    /// order, before any later send can overtake.
    pub(crate) fn attach(&self, actor: ActorRef<M>, counters: Arc<Counters>) {
        let mut s = self.lock();
        while let Some(msg) = s.buffer.pop_front() {
            counters.accept();
            match actor.cast(msg) {
                Ok(()) => {}
                Err(MessagingErr::SendErr(msg)) => {
                    // Died already: keep it for the next incarnation.
                    counters.unaccept();
                    s.buffer.push_front(msg);
                    return;
                }
                Err(_) => {
                    counters.unaccept();
                    return;
                }
            }
        }
        s.phase = Phase::Attached(actor, counters);
    }
}

/// A slot's message counts, for `glide status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SlotCounts {
    /// Accepted and never handled (died with an incarnation, or buffered when it closed).
    pub(crate) lost: u64,
    /// Refused to senders.
    pub(crate) refused: u64,
    /// Accepted and not handled yet: in the restart buffer or the current incarnation's
    /// mailbox.
    pub(crate) depth: u64,
}

/// What the supervisor does to a slot without knowing its message type.
pub(crate) trait SlotControl: Send + Sync + 'static {
    /// The current incarnation died or is being stopped for a restart: count what was left
    /// in its mailbox as lost and buffer from now on. Returns the messages lost.
    fn detach(&self) -> u64;
    /// The child ended for good: refuse from now on; buffered messages count as lost.
    fn close(&self) -> u64;
    /// Lost and refused so far, and the mailbox depth now.
    fn counts(&self) -> SlotCounts;
    /// The current incarnation's cell, when attached.
    fn cell(&self) -> Option<ActorCell>;
}

impl<M: Message> SlotControl for Slot<M> {
    fn detach(&self) -> u64 {
        let mut s = self.lock();
        let lost = match std::mem::replace(&mut s.phase, Phase::Detached) {
            Phase::Attached(_, c) => c.unprocessed(),
            Phase::Detached | Phase::Closed => 0,
        };
        s.lost += lost;
        lost
    }

    fn close(&self) -> u64 {
        let mut s = self.lock();
        let mut lost = match std::mem::replace(&mut s.phase, Phase::Closed) {
            Phase::Attached(_, c) => c.unprocessed(),
            Phase::Detached | Phase::Closed => 0,
        };
        lost += s.buffer.len() as u64;
        s.buffer.clear();
        s.lost += lost;
        lost
    }

    fn counts(&self) -> SlotCounts {
        let s = self.lock();
        let in_mailbox = match &s.phase {
            Phase::Attached(_, c) => c.unprocessed(),
            Phase::Detached | Phase::Closed => 0,
        };
        SlotCounts { lost: s.lost, refused: s.refused, depth: s.buffer.len() as u64 + in_mailbox }
    }

    fn cell(&self) -> Option<ActorCell> {
        match &self.lock().phase {
            Phase::Attached(a, _) => Some(a.get_cell()),
            _ => None,
        }
    }
}

/// A stable address of one child of a supervision tree: valid across restarts. Cheap to
/// clone. Get one from the tree's [`super::Registry`].
pub struct Handle<M> {
    slot: Arc<Slot<M>>,
}

impl<M> Clone for Handle<M> {
    fn clone(&self) -> Self {
        Self { slot: self.slot.clone() }
    }
}

impl<M> fmt::Debug for Handle<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Handle").field("path", &self.slot.path).finish()
    }
}

impl<M: Message> Handle<M> {
    pub(crate) fn new(slot: Arc<Slot<M>>) -> Self {
        Self { slot }
    }

    /// The child's path in the tree (`ugv/planner`).
    pub fn path(&self) -> &str {
        &self.slot.path
    }

    /// Send `msg` to the current incarnation, or buffer it for the next one while the child
    /// restarts. See the module documentation for what `Ok` promises.
    pub fn send(&self, msg: M) -> Result<(), SendError<M>> {
        let mut s = self.slot.lock();
        let msg = match &s.phase {
            Phase::Attached(actor, counters) => {
                counters.accept();
                match actor.cast(msg) {
                    Ok(()) => return Ok(()),
                    // The incarnation died and its supervisor has not detached the slot yet.
                    Err(MessagingErr::SendErr(msg)) => {
                        counters.unaccept();
                        let lost = match std::mem::replace(&mut s.phase, Phase::Detached) {
                            Phase::Attached(_, c) => c.unprocessed(),
                            _ => 0,
                        };
                        s.lost += lost;
                        msg
                    }
                    // Only a wrongly typed ref fails this way, and a `Handle<M>` is typed; the
                    // message is gone, so it is counted and logged rather than hidden.
                    Err(e) => {
                        counters.unaccept();
                        s.lost += 1;
                        tracing::error!(actor = %self.slot.path, error = %e, "message lost: ractor refused a typed cast");
                        return Ok(());
                    }
                }
            }
            Phase::Detached => msg,
            Phase::Closed => {
                s.refused += 1;
                return Err(SendError::Stopped(msg));
            }
        };
        if !s.buffers {
            s.refused += 1;
            return Err(SendError::Stopped(msg));
        }
        if s.buffer.len() >= self.slot.capacity {
            s.refused += 1;
            return Err(SendError::Full(msg));
        }
        s.buffer.push_back(msg);
        Ok(())
    }

    /// Ask and wait for the reply: `build` makes the request around the reply port.
    /// Delivery is certain only when this returns `Ok`.
    pub async fn call<R, F>(&self, build: F, timeout: Duration) -> Result<R, CallError>
    where
        R: Send + 'static,
        F: FnOnce(RpcReplyPort<R>) -> M,
    {
        let (tx, rx) = ractor::concurrency::oneshot();
        match self.send(build(tx.into())) {
            Ok(()) => {}
            Err(SendError::Full(_)) => return Err(CallError::Full),
            Err(SendError::Stopped(_)) => return Err(CallError::Stopped),
        }
        match tokio::time::timeout(timeout, rx).await {
            Ok(Ok(r)) => Ok(r),
            Ok(Err(_)) => Err(CallError::Dropped),
            Err(_) => Err(CallError::Timeout(timeout)),
        }
    }

    /// The current incarnation's `ActorRef`, if one is running (it goes stale on failure:
    /// prefer [`Handle::send`]).
    pub fn actor_ref(&self) -> Option<ActorRef<M>> {
        match &self.slot.lock().phase {
            Phase::Attached(a, _) => Some(a.clone()),
            _ => None,
        }
    }

    /// Messages waiting in the restart buffer.
    pub fn buffered(&self) -> usize {
        self.slot.lock().buffer.len()
    }
}
