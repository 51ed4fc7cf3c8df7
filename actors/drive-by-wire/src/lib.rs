//! Drive-by-wire: the only way the runtime touches the ground vehicle.
//!
//! * [`codec`]: PACMOD 3 messages to and from CAN frames (pure, checked against the DBC).
//! * [`bus`]: the async [`bus::CanBus`] trait, its SocketCAN and CAN-over-UDP (cannelloni)
//!   implementations, candump logs.
//! * [`sim_pacmod`]: the simulator's PACMOD, steppable synchronously, as a `CanBus`, or
//!   served at the far end of a CAN-over-UDP tunnel.
//! * [`core`]: the pure state machine [`core::DriveByWire`]: firmware check, enable sequence,
//!   safety envelope, deadman and faults. The lock-step simulator steps it directly.
//! * [`actor`]: the thin shell running the core at 30 Hz over a `CanBus`.
//! * [`safe_state`]: the blocking brake hold for the supervisor's safe-state hook.
//!
//! When PACMOD stops hearing commands (~100 ms), or is disabled, the cart is in *manual*
//! mode: nobody brakes. So every failure upstream is answered with active braking while
//! staying enabled; only a human override disables.

#![warn(missing_docs, unreachable_pub)]

pub mod codec;
pub mod config;
pub mod core;

pub use config::DriveByWireConfig;
#[cfg(feature = "shell")]
pub mod actor;
pub mod bus;
#[cfg(feature = "shell")]
pub mod safe_state;
pub mod sim_pacmod;
