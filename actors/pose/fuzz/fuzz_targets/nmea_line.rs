//! Arbitrary bytes as an NMEA stream: split into lines, parsed, fused into fixes. Nothing
//! may panic, every line is counted once, and every fix is finite.

#![no_main]

use glide_params::Datum;
use glide_pose::lines::{LineSplitter, Piece};
use glide_pose::{PoseSourceConfig, PoseSourceCore};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = glide_pose::nmea::parse_line(data);
    let mut core = PoseSourceCore::new(&PoseSourceConfig::default(), &Datum::default());
    let mut splitter = LineSplitter::new(256);
    let mut lines = 0u64;
    let mut overlong = 0u64;
    let mut t = 0u64;
    splitter.push(data, |p| match p {
        Piece::Line(l) => {
            lines += 1;
            t += 10_000;
            for f in core.on_line(l, t) {
                assert!(f.pose.is_finite() && f.z_m.is_finite(), "{f:?}");
            }
        }
        Piece::Overlong => {
            overlong += 1;
            core.count_overlong(0);
        }
    });
    let c = core.counters();
    assert_eq!(c.sentences + c.bad.total(), lines + overlong);
});
