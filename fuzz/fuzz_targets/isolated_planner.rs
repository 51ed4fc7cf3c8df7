//! The isolated planner's request decoder takes bytes from the shared-memory channel (a
//! child process's input): it must never panic, whatever arrives; what it accepts must be
//! safe to plan on; and the host must keep answering after a refused request.

#![no_main]

use glide_messages::geometry::{Point2, Pose2};
use glide_planner::core::PlannerInput;
use glide_planner::isolated::{encode_request, PlannerHost};
use glide_planner::PlannerConfig;
use glide_runtime::config::UgvParams;
use glide_runtime::isolation::IsolatedActor;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let config = PlannerConfig { max_expansions: 2_000, ..PlannerConfig::default() };
    let mut host = PlannerHost::new(config, &UgvParams::default());
    if host.handle(data).is_ok() {
        // Whatever it accepted (a window, a pose, a target), a plan may follow.
        for input in [PlannerInput::Pose(Pose2::new(1.0, 1.0, 0.5)), PlannerInput::Target(Some(Point2::new(6.0, 3.0)))]
        {
            let _ = host.handle(&encode_request(&input, 2, 0));
        }
    }
    assert!(host.handle(&[0xff; 3]).is_err(), "a malformed request is refused and the host carries on");
});
