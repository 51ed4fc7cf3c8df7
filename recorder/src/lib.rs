//! The flight recorder: what a vehicle knew and decided, as MCAP files that Foxglove opens
//! and that replay through the cores.
//!
//! A [`Recorder`] takes messages — a log time (UTC nanoseconds), a channel, bytes — and
//! writes chunked MCAP into a directory: files rotate by size and age, the directory stays
//! under a disk quota (oldest files first, never the current one; when the quota still
//! cannot be met, views stop and [`Alarm::QuotaExceeded`] is raised), and chunks close at
//! least every [`RecorderConfig::chunk_interval_s`], each written whole, so a killed
//! process loses at most the open chunk and its file reads up to the last closed one
//! ([`read`] reads such files). Every file starts with [`FileMetadata`]: the binary's
//! version and commit, the vehicle's config, the fleet datum.
//!
//! Channels are of two kinds ([`ChannelKind`]): *core inputs*, never dropped (postcard of the
//! serde value, see [`codec`]), and *views* for people, dropped first and counted, with
//! Foxglove's well-known schemas as JSON ([`foxglove`]); camera frames become JPEG views with
//! their detections drawn over them ([`camera`]). [`RecorderQueue`] puts a recorder
//! behind bounded queues and a writer thread for a live vehicle.
//!
//! # Why the `mcap` crate and not the Foxglove SDK
//!
//! `foxglove` 0.30 is built on this same `mcap` 0.26 and adds, even with `default-features =
//! false, features = ["zstd"]`, prost and prost-types (its schemas are protobuf types),
//! arc-swap, bytes, delegate, parking_lot, smallvec and tracing: it can only add
//! to the build, and on two cores the build is what a change costs (this crate's whole tree,
//! zstd's C sources included, took 2.5 min of CPU from cold here). `mcap` alone (zstd; no
//! lz4, no tokio) is the writer and reader, and exposes what the recorder must control: when
//! a chunk closes ([`mcap::Writer::flush`]), buffered chunks (so a crash never leaves a half
//! chunk behind a valid header), metadata records. Foxglove recognises its well-known
//! schemas by name, so JSON-schema channels of those names show in its panels with no
//! set-up and no protobuf build.

#![warn(missing_docs, unreachable_pub)]

pub mod build;
pub mod camera;
mod channel;
pub mod codec;
mod config;
mod error;
mod file;
pub mod foxglove;
pub mod metadata;
mod naming;
mod priority;
mod queue;
mod quota;
pub mod read;
mod recorder;
mod sink;

pub use channel::{ChannelId, ChannelKind, ChannelSpec, Schema};
pub use config::{ChunkCompression, RecorderConfig};
pub use error::{CodecError, ReadError, RecordError};
pub use metadata::FileMetadata;
pub use priority::yield_to_the_vehicle;
pub use queue::{Pushed, RecorderQueue, RecorderThread};
pub use recorder::{Alarm, Recorder, RecorderStats, Written};
