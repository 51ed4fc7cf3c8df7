//! Inputs shared by the mapping tests.

#![allow(dead_code)]

use glide_messages::geometry::Point2;
use glide_messages::wire::{Meta, VehicleId};

/// One second, microseconds.
pub(crate) const S: u64 = 1_000_000;

/// The identity of a scout's report.
pub(crate) fn meta() -> Meta {
    Meta { source: VehicleId(3), boot_epoch: 1, seq: 1, stamp_us: 0 }
}

/// An axis-aligned square of half-side `half` centred at `(cx, cy)`, counter-clockwise.
pub(crate) fn square(cx: f64, cy: f64, half: f64) -> Vec<Point2> {
    vec![
        Point2::new(cx - half, cy - half),
        Point2::new(cx + half, cy - half),
        Point2::new(cx + half, cy + half),
        Point2::new(cx - half, cy + half),
    ]
}
