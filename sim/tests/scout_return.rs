//! The lock-step scout flies PX4's own return: with its battery run down on a task, the
//! companion commands return to launch, and the airframe flies home, lands and disarms
//! there, as the live one does against the same simulated PX4.

use glide_autopilot::sim::{Px4Mode, SimBatteryConfig};
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::wire::{Meta, ScoutTask, WireMessage};
use glide_messages::VehicleId;
use glide_sim::fleet_link::FleetHub;
use glide_sim::scout_stack::ScoutStack;
use glide_sim::{SimConfig, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Where the scout takes off and hovers at the start: its home.
const HOME: Point2 = Point2::new(20.0, 20.0);

#[test]
fn a_scout_whose_battery_runs_low_on_a_task_flies_home_lands_and_disarms() {
    // 2 Ah at about 18 A: 1 % in 4 s. From 35 %, the companion's return (at 25 %) comes
    // after about 40 s on the task, well before PX4's own critical level (7 %).
    let battery = SimBatteryConfig { capacity_mah: 2_000.0, initial_percent: 35.0, ..SimBatteryConfig::default() };
    let cfg = SimConfig { scout_battery: battery, ..SimConfig::default() };
    let w = World {
        name: "open".into(),
        bounds_m: [200.0, 200.0],
        start: Pose2::new(10.0, 10.0, 0.0),
        victims: vec![Point2::new(190.0, 190.0)],
        obstacles: Vec::new(),
        obstacle_boxes: Vec::new(),
        area: glide_sim::world::bounds_area([200.0, 200.0]),
    };
    let hub = FleetHub::new();
    let ugv = hub.endpoint(VehicleId(1));
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut scout = ScoutStack::new(&cfg, VehicleId(3), &w, HOME, &hub, &mut rng);
    let (dt_us, mut farthest_m, mut returned) = (50_000u64, 0.0f64, false);
    for k in 0..(400e6 as u64 / dt_us) {
        let now = k * dt_us;
        if k % 10 == 0 {
            let meta = Meta { source: VehicleId(1), boot_epoch: 1, seq: k, stamp_us: now };
            let task = ScoutTask {
                meta,
                scout: VehicleId(3),
                target: Point2::new(150.0, 150.0),
                altitude_m: 15.0,
                lead_offset_m: 15.0,
            };
            ugv.send(WireMessage::ScoutTask(task)).unwrap();
        }
        scout.step(now, dt_us as f64 * 1e-6, &w, &mut rng);
        farthest_m = farthest_m.max(scout.ground().distance(HOME));
        returned |= scout.px4().mode() == Px4Mode::Return;
        if returned && !scout.px4().armed() {
            break;
        }
    }
    assert!(farthest_m > 50.0, "the scout flew out on its task first: {farthest_m:.1} m from home");
    assert!(returned, "PX4 returned to launch (mode {:?})", scout.px4().mode());
    assert!(!scout.px4().armed(), "it landed and disarmed within the run: {:?}", scout.px4().return_phase());
    let at = scout.model.position;
    assert!(scout.ground().distance(HOME) < 2.5 && at[2] < 0.3, "landed at home: {at:?}");
    assert!(scout.px4().battery().remaining_percent() > 7, "before PX4's own critical level");
}
