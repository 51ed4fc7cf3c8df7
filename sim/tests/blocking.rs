//! Recovery's blocking area through the lock-step executor of the UGV's flow: the cells
//! that immobilised the vehicle stay occupied for `recovery.blocked_hold_s` whatever the
//! LiDAR reports meanwhile, and the LiDAR clears them as usual afterwards.

use glide_mapping::LidarWindow;
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::VehicleId;
use glide_recovery::RecoveryConfig;
use glide_roles::lockstep::LockStep;
use glide_roles::ugv::{Delivery, UgvConfig, UgvFlow, UgvOutput};
use glide_tracking::node::TrackingMsg;
use glide_tracking::Arrival;

/// A LiDAR window that sees every cell of 20 m x 20 m around `at` free.
fn all_free(at: Point2) -> LidarWindow {
    let g = GridGeometry { origin: Point2::new(at.x - 10.0, at.y - 10.0), resolution_m: 0.5, width: 40, height: 40 };
    let mut w = LidarWindow::new(g);
    for y in 0..40 {
        for x in 0..40 {
            w.set(x, y, CellState::Free);
        }
    }
    w
}

#[test]
fn the_blocking_area_holds_against_lidar_free_space_then_clears() {
    let hold_s = 60.0;
    let recovery =
        RecoveryConfig { stop_hold_s: 0.0, back_off_distance_m: 0.0, blocked_hold_s: hold_s, ..Default::default() };
    let cfg = UgvConfig { recovery, ..UgvConfig::default() };
    let mut ex = LockStep::new(UgvFlow::new(&cfg, VehicleId(1), 1, None, None));
    // The vehicle stands at 50, 50 facing east and does not move: its wheels are blocked.
    let pose = Pose2::new(50.0, 50.0, 0.0);
    let victim = Point2::new(80.0, 50.0);
    // Just beyond the front bumper: inside the blocking area.
    let front = Point2::new(50.0 + cfg.ugv.length_m / 2.0 + 0.5, 50.0);
    let tick_us = ex.flow().tracking_period_us();
    ex.inject(104, UgvOutput::KnownVictims(vec![victim]));
    let mut blocked_at = None;
    let mut now_us = 0;
    while now_us < 100_000_000 {
        ex.advance(now_us);
        if now_us % 100_000 < tick_us {
            // The LiDAR sees everything free at 10 Hz, the blocked cells included.
            ex.inject(101, UgvOutput::Lidar(all_free(pose.position())));
        }
        ex.inject(100, UgvOutput::Pose { pose, speed_mps: 0.0 });
        ex.deliver(103, Delivery::Tracking(TrackingMsg::Tick));
        ex.settle().unwrap();
        let state = ex.flow().mapping.mapper().map().state_at(front);
        match blocked_at {
            None if state == CellState::Occupied => {
                blocked_at = Some(now_us);
                // The victim is given up: nothing more is commanded, no second
                // immobilisation renews the hold.
                let arrival = Arrival { plan_seq: 0, victim, standoff_m: 0.0, at_s: now_us as f64 * 1e-6 };
                ex.inject(104, UgvOutput::Arrival(arrival));
            }
            Some(t) if now_us < t + (hold_s * 1e6) as u64 => {
                assert_eq!(state, CellState::Occupied, "released early at {now_us} us");
            }
            _ => {}
        }
        now_us += tick_us;
    }
    let t = blocked_at.expect("the stuck vehicle reported its blocking area");
    assert!(t < 20_000_000, "immobilisation found within 20 s, at {t} us");
    assert_eq!(ex.flow().mapping.mapper().map().state_at(front), CellState::Free, "after the hold the LiDAR clears it");
    assert_eq!(ex.flow().sinks.recovery_requests, 1);
}
