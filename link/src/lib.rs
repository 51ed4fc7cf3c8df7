//! The GLIDE inter-vehicle link: compact messages between vehicles, nothing lost, nothing
//! applied twice, every frame authenticated.
//!
//! * [`stream`]: which messages share a sequence and what the link promises for each.
//! * [`frame`]: the link frame's layout and its parser, which never panics.
//! * [`seal`] with [`key`] and [`keyfile`]: XChaCha20-Poly1305 over every frame, the fleet
//!   key and its file.
//! * [`delivery`]: the delivery protocol as a sans-IO step function ([`Endpoint`]).
//! * [`store`]: the durable outbox and the receiver's marks in redb ([`LinkStore`]).
//! * `shell` (feature `shell`, on by default): the Zenoh peer session that drives an
//!   endpoint, as the runtime's `Link` (`ZenohLink`).
//!
//! The core holds no transport: a shell feeds an [`Endpoint`] the bytes that arrive, the
//! time and the messages the [`LinkStore`] made durable, and puts the frames it emits on
//! the wire to each peer. `README.md` beside this crate describes the frame layout, the
//! streams' invariants and the durability guarantee.

#![forbid(unsafe_code)]

pub mod delivery;
pub mod frame;
pub mod identity;
pub mod key;
pub mod keyfile;
pub mod reject;
pub mod seal;
#[cfg(feature = "shell")]
pub mod shell;
pub mod store;
pub mod stream;

pub use delivery::{
    Bandwidth, ComposeError, Composer, Counters, Delivered, DeliveryConfig, Endpoint, EndpointSetup, Floor, Input,
    Mark, Output, Persist, Prepared, Restored,
};
pub use frame::{parse, Frame, FrameError};
pub use identity::{EntryKey, Expiry, MessageId, Outgoing};
pub use key::{FleetKey, KeyId, Keyring};
pub use keyfile::{keygen, load_key_file, KeyFileError};
pub use reject::{RejectCounts, RejectReason};
pub use store::{LinkStore, Receipt, SendError, Sent, StoreConfig, StoreError};
pub use stream::{Priority, Stream, StreamClass};
