//! The shell adds nothing to its node: under tokio's paused clock, the windows the live
//! mapping actor publishes (each with the vehicle clock's time) are exactly what the bare
//! node gives for the same inputs at the same times, bit for bit — the blocking area's hold
//! and release included.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_mapping::actor::{MappingActor, MappingArgs, MappingMsg};
use glide_mapping::node::{GridUpdate, MappingNode};
use glide_mapping::{LidarWindow, MappingConfig};
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport, VehicleId};
use glide_messages::{Point2, Pose2};
use glide_runtime::clock::monotonic_us;
use glide_runtime::config::UgvParams;
use ractor::Actor;

fn free_window(at: Point2) -> LidarWindow {
    let g = GridGeometry { origin: Point2::new(at.x - 5.0, at.y - 5.0), resolution_m: 0.5, width: 20, height: 20 };
    let mut w = LidarWindow::new(g);
    for y in 0..20 {
        for x in 0..20 {
            w.set(x, y, if x == 15 { CellState::Occupied } else { CellState::Free });
        }
    }
    w
}

#[tokio::test(start_paused = true)]
async fn the_live_shell_reproduces_its_node_bit_for_bit() {
    let config = MappingConfig { window_width_cells: 80, window_height_cells: 80, ..MappingConfig::default() };
    let ugv = UgvParams::default();
    let outputs: Arc<Mutex<Vec<(u64, GridUpdate)>>> = Arc::default();
    let sink_outputs = outputs.clone();
    let args = MappingArgs {
        config: config.clone(),
        ugv: ugv.clone(),
        area: None,
        sink: Arc::new(move |u| sink_outputs.lock().unwrap().push((monotonic_us(), u))),
        tap: None,
    };
    let (actor, handle) = Actor::spawn(None, MappingActor, args).await.expect("spawn");
    let t0 = monotonic_us();
    let square =
        |x: f64| vec![Point2::new(x, -1.0), Point2::new(x + 1.0, -1.0), Point2::new(x + 1.0, 1.0), Point2::new(x, 1.0)];
    let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq: 1, stamp_us: 0 };
    let mut script = Vec::new();
    for k in 0..60u64 {
        let at = Point2::new(0.1 * k as f64, 0.0);
        script.push((100_000 * k + 1_000, MappingMsg::Lidar(free_window(at))));
        script.push((100_000 * k + 2_000, MappingMsg::Pose(Pose2::new(at.x, at.y, 0.0))));
    }
    script.push((
        1_500_000,
        MappingMsg::Obstacle(ObstacleReport {
            meta,
            footprint: square(12.0),
            class: ObstacleClass::Wall,
            confidence: 1.0,
        }),
    ));
    // Held for 2 s, right in front: the LiDAR sees it free meanwhile and clears it after.
    script.push((2_500_000, MappingMsg::Blocked { footprint: square(4.0), hold_us: 2_000_000 }));
    script.sort_by_key(|(t, _)| *t);
    let mut inputs = Vec::new();
    for (offset_us, msg) in script {
        tokio::time::sleep(Duration::from_micros(t0 + offset_us - monotonic_us())).await;
        inputs.push((monotonic_us(), msg.clone()));
        actor.cast(msg).unwrap();
    }
    actor.drain().unwrap();
    handle.await.unwrap();
    let live = outputs.lock().unwrap().clone();

    let mut node = MappingNode::new(config, &ugv);
    let mut replayed = Vec::new();
    for (t, msg) in inputs {
        node.handle(t, msg, &mut |u| replayed.push((t, u))).unwrap();
    }
    assert!(live.len() > 10, "the shell published: {}", live.len());
    assert!(live.iter().any(|(_, u)| u.change.new_obstacles), "the blocking area reached the window");
    assert_eq!(replayed, live);
}
