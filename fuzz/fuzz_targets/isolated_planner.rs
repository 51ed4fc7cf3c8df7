//! The isolated planner's request decoder takes bytes from the shared-memory channel (a
//! child process's input): it must never panic, whatever arrives, and the process must keep
//! answering after a refused request.

#![no_main]

use glide_planner::isolated::PlannerHost;
use glide_planner::PlannerConfig;
use glide_runtime::config::UgvParams;
use glide_runtime::isolation::IsolatedActor;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut host = PlannerHost::new(PlannerConfig::default(), &UgvParams::default());
    let _ = host.handle(data);
    // A malformed request is refused and the host carries on.
    assert!(host.handle(&[0xff; 3]).is_err());
});
