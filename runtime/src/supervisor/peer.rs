//! Sinks that forward to a peer actor through its stable [`Handle`].
//!
//! Actor crates take their outputs as plain closures (sinks) when their child specs are
//! made, but handles come from the tree's registry, which exists only once the tree is
//! built. A [`Peer`] is the late-bound slot in between: the sink captures it, the tree
//! fills it right after it is built and before it starts. A handle stays valid across the
//! peer's restarts (messages are buffered meanwhile), so the wiring never breaks.

use std::sync::{Arc, OnceLock};

use super::{Handle, LookupError, Registry};
use ractor::Message;

/// A peer actor by name, bound to its handle once the tree exists.
pub struct Peer<M: Message> {
    name: &'static str,
    handle: Arc<OnceLock<Handle<M>>>,
}

impl<M: Message> Clone for Peer<M> {
    fn clone(&self) -> Self {
        Self { name: self.name, handle: self.handle.clone() }
    }
}

impl<M: Message> Peer<M> {
    /// The peer named `name` in this vehicle's tree.
    pub fn named(name: &'static str) -> Self {
        Self { name, handle: Arc::new(OnceLock::new()) }
    }

    /// Bind to the peer's handle in `registry`.
    pub fn bind(&self, registry: &Registry) -> Result<(), LookupError> {
        let h = registry.handle::<M>(self.name)?;
        let _ = self.handle.set(h);
        Ok(())
    }

    /// The handle, once bound.
    pub fn handle(&self) -> Option<&Handle<M>> {
        self.handle.get()
    }

    /// Send `msg`; a refused message is already counted in the peer's status (lost or
    /// refused), and a sink has nobody to return it to, so it is dropped here.
    pub fn send(&self, msg: M) {
        match self.handle.get() {
            Some(h) => {
                if h.send(msg).is_err() {
                    tracing::debug!(peer = self.name, "message refused");
                }
            }
            None => tracing::debug!(peer = self.name, "peer not bound yet; message dropped"),
        }
    }
}
