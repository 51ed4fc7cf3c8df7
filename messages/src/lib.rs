//! The types every part of GLIDE exchanges.
//!
//! * [`wire`]: inter-vehicle messages (victim detections, obstacle reports, …), each
//!   under 1 kB once framed, and the versioned [`frame`] they travel in.
//! * [`local`]: in-vehicle messages between actors of one process (control commands,
//!   plans, map-change notices).
//! * [`shm`]: `#[repr(C)]` headers that travel as iceoryx2 user headers in front of
//!   image and grid payloads.
//! * [`area`]: the fleet's operating area.
//! * [`geometry`] and [`grid`]: the ENU primitives and the occupancy-grid view shared by
//!   mapping, planning and ordering.
//!
//! This crate depends on nothing else of GLIDE's; every other crate depends on it.
//! The world frame is ENU (REP-103): x east, y north, headings counter-clockwise from east.

#![warn(missing_docs, unreachable_pub)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod area;
pub mod frame;
pub mod geometry;
pub mod grid;
pub mod local;
pub mod shm;
pub mod wire;

pub use area::Area;
pub use frame::{decode_frame, encode_frame, FrameError, FRAME_MAGIC, FRAME_VERSION, MAX_FRAME_LEN};
pub use geometry::{CellBox, Point2, Pose2};
pub use wire::{MessageKind, Meta, VehicleId, WireMessage};
