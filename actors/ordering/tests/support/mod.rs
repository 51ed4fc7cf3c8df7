//! Inputs shared by the ordering node's tests: a window, victims, a mission's script.

#![allow(dead_code)]

use std::sync::Arc;

use glide_messages::geometry::CellBox;
use glide_messages::grid::GridGeometry;
use glide_messages::local::MapChange;
use glide_messages::{Point2, Pose2};
use glide_ordering::node::OrderingMsg;

pub(crate) const S: u64 = 1_000_000;
pub(crate) const GEOMETRY: GridGeometry =
    GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 0.5, width: 120, height: 80 };
pub(crate) const VEHICLE: Pose2 = Pose2::new(30.25, 35.25, 0.0);

pub(crate) fn victims() -> Vec<Point2> {
    vec![Point2::new(10.25, 10.25), Point2::new(50.25, 10.25)]
}

/// A window of free cells with the given cells occupied, and the change notice for them.
pub(crate) struct Window {
    pub(crate) cells: Vec<u8>,
    pub(crate) seq: u64,
}

impl Window {
    pub(crate) fn new() -> Self {
        Window { cells: vec![1; GEOMETRY.len()], seq: 0 }
    }

    /// The map message for the window as it is, `changed` the box of what changed.
    pub(crate) fn msg(&mut self, changed: CellBox, new_obstacles: bool) -> OrderingMsg {
        self.seq += 1;
        OrderingMsg::Map {
            change: MapChange { seq: self.seq, changed, new_obstacles },
            geometry: GEOMETRY,
            cells: Arc::from(&self.cells[..]),
        }
    }

    /// Occupy `cells` and return the map message announcing them.
    pub(crate) fn occupy(&mut self, cells: &[(u32, u32)]) -> OrderingMsg {
        let mut changed = CellBox::EMPTY;
        for &(x, y) in cells {
            self.cells[GEOMETRY.index(x, y)] = 2;
            changed.include(x, y);
        }
        self.msg(changed, true)
    }

    pub(crate) fn all(&mut self) -> OrderingMsg {
        self.msg(CellBox { x0: 0, y0: 0, x1: GEOMETRY.width, y1: GEOMETRY.height }, false)
    }
}

/// A mission's worth of inputs: victims found and refined, the window changing near and far
/// from the legs, the vehicle moving, victims reached.
pub(crate) fn script() -> Vec<(u64, OrderingMsg)> {
    let mut w = Window::new();
    let mut msgs = vec![(0, OrderingMsg::Victims(victims())), (0, w.all())];
    let mut found = victims();
    for k in 0..80u32 {
        let t = u64::from(k) * S / 10;
        let x = 30.25 - 0.2 * f64::from(k);
        msgs.push((t, OrderingMsg::Pose(Pose2::new(x, 35.25 - 0.3 * f64::from(k), 0.5))));
        match k % 10 {
            2 => msgs.push((t, w.occupy(&[(60 - k / 2, 30 + k / 4), (61 - k / 2, 30 + k / 4)]))),
            5 => msgs.push((t, w.occupy(&[(119, 79 - k / 10)]))),
            7 if k == 27 => {
                found.push(Point2::new(40.25, 30.25));
                msgs.push((t, OrderingMsg::Victims(found.clone())));
            }
            7 if k == 57 => msgs.push((t, OrderingMsg::Arrived { goal: found[2], max_m: 1.5 })),
            _ => {}
        }
    }
    msgs
}
