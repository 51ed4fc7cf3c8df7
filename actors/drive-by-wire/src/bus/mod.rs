//! The CAN bus the drive-by-wire actor talks through.
//!
//! `embedded_can` has no async traits, so [`CanBus`] is ours: an async send / receive over
//! any [`embedded_can::Frame`]. Three transports implement it:
//!
//! * [`SocketCanBus`]: the real bus (SocketCAN through tokio, with bus-off detection and
//!   recovery);
//! * [`UdpCanBus`]: CAN over UDP in the [`cannelloni`] format, to a `cannelloni` gateway on a
//!   real bus or to the simulated PACMOD of another process
//!   ([`crate::sim_pacmod::serve_udp`]); [`BlockingUdpCan`] is its twin for the brake hold;
//! * [`crate::sim_pacmod::SimPacmodBus`]: the simulator's PACMOD in the same process.
//!
//! [`DbwBus`] is whichever the config asks for. [`LoggedBus`] wraps a bus, writes every frame
//! to a [`CandumpWriter`] (`candump -L` format) and shows it to a [`FrameObserver`] if given;
//! [`replay`] reads such a log back through the decoder.

mod candump;
pub mod cannelloni;
mod logged;
#[cfg(feature = "shell")]
mod socket;
#[cfg(feature = "shell")]
mod udp;
#[cfg(feature = "shell")]
mod vehicle;

pub use candump::{replay, CandumpWriter, ReplayError, ReplayedFrame};
pub use logged::{Direction, FrameObserver, LoggedBus};
#[cfg(feature = "shell")]
pub use socket::SocketCanBus;
#[cfg(feature = "shell")]
pub use udp::{BlockingUdpCan, UdpCanBus};
#[cfg(feature = "shell")]
pub use vehicle::{open_bus, DbwBus, OpenBusError, VehicleBus};

use std::future::Future;

/// Why a bus operation failed.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The controller went bus-off; recovery has been started.
    #[error("CAN controller is bus-off on {0}")]
    BusOff(String),
    /// Another error frame (error-passive, protocol violation, ...).
    #[error("CAN error on {iface}: {detail}")]
    ErrorFrame {
        /// Interface.
        iface: String,
        /// What the error frame said.
        detail: String,
    },
    /// The socket failed.
    #[error("CAN I/O on {iface}: {source}")]
    Io {
        /// Interface.
        iface: String,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The bus is gone (the simulator or the peer shut down).
    #[error("CAN bus closed")]
    Closed,
}

/// An async CAN bus carrying classical frames of type `Frame`.
///
/// `recv` must be cancel-safe: the actor polls it in a `select!` against its command timer,
/// and a frame must not be lost when the timer wins.
pub trait CanBus: Send {
    /// The frame type of this bus.
    type Frame: embedded_can::Frame + Send + Sync;

    /// The interface name (for logs).
    fn interface(&self) -> &str;

    /// Queue one frame for transmission.
    fn send(&mut self, frame: &Self::Frame) -> impl Future<Output = Result<(), BusError>> + Send;

    /// The next received data frame.
    fn recv(&mut self) -> impl Future<Output = Result<Self::Frame, BusError>> + Send;
}
