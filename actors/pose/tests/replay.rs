//! The recorded-looking replay `fixtures/rtk-drive.nmea` (written by
//! `scripts/make-nmea-fixture`): every epoch gives the body-centre pose the script computed
//! with its own WGS-84 → ECEF → ENU conversion, within 1 cm, with the fix quality of the
//! drive (RTK fixed, float, single, a silent second, fixed again); and the gate stops
//! motion on the drop to single and on the silence, and allows it again after `recover_s`.

use std::path::PathBuf;

use glide_params::Datum;
use glide_pose::{
    AntennaOffset, FixQuality, GateConfig, HeadingOrigin, HoldReason, Motion, PoseFix, PoseGate, PoseSourceConfig,
    PoseSourceCore,
};
use serde::Deserialize;

#[derive(Deserialize)]
struct Expected {
    datum: Datum,
    antenna: AntennaOffset,
    line_times_us: Vec<u64>,
    fixes: Vec<ExpectedFix>,
}

#[derive(Deserialize)]
struct ExpectedFix {
    time_us: u64,
    x_m: f64,
    y_m: f64,
    z_m: f64,
    heading_rad: f64,
    speed_mps: f64,
    quality: u8,
    sigma_m: f64,
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

fn replay() -> (Expected, Vec<PoseFix>, glide_pose::SourceCounters) {
    let expected: Expected =
        serde_json::from_str(&std::fs::read_to_string(fixture("rtk-drive.expected.json")).unwrap()).unwrap();
    let text = std::fs::read(fixture("rtk-drive.nmea")).unwrap();
    let cfg = PoseSourceConfig { antenna: expected.antenna, ..PoseSourceConfig::default() };
    let mut core = PoseSourceCore::new(&cfg, &expected.datum);
    let mut splitter = glide_pose::LineSplitter::new(cfg.max_line_bytes);
    let mut lines = Vec::new();
    splitter.push(&text, |p| {
        if let glide_pose::lines::Piece::Line(l) = p {
            lines.push(l.to_vec());
        }
    });
    assert_eq!(lines.len(), expected.line_times_us.len(), "one receive time per line");
    let mut fixes = Vec::new();
    for (line, &t) in lines.iter().zip(&expected.line_times_us) {
        fixes.extend(core.on_line(line, t));
    }
    fixes.extend(core.flush());
    (expected, fixes, core.counters())
}

#[test]
fn the_replay_gives_the_expected_enu_poses_and_qualities() {
    let (expected, fixes, counters) = replay();
    assert_eq!(fixes.len(), expected.fixes.len());
    // A stream's first epoch is handed out before the core has seen that the stream carries
    // a heading: no heading yet, so the lever arm is not applied (only its height).
    assert_eq!(fixes[0].heading_origin, HeadingOrigin::None);
    assert!(fixes[1..].iter().all(|f| f.heading_origin == HeadingOrigin::TrueHeading));
    let mut worst = 0.0f64;
    for (got, want) in fixes.iter().zip(&expected.fixes).skip(1) {
        assert_eq!(got.time_us, want.time_us);
        assert_eq!(got.quality, FixQuality::from_gga(want.quality).unwrap(), "at {} µs", want.time_us);
        let d = (got.pose.x - want.x_m).hypot(got.pose.y - want.y_m).hypot(got.z_m - want.z_m);
        worst = worst.max(d);
        assert!(
            d < 0.01,
            "at {} µs: {:?} vs ({}, {}, {}): {d} m",
            want.time_us,
            got.pose,
            want.x_m,
            want.y_m,
            want.z_m
        );
        assert!((got.pose.heading_rad - want.heading_rad).abs() < 1e-6, "heading at {} µs", want.time_us);
        assert!((got.speed_mps.unwrap() - want.speed_mps).abs() < 1e-4);
        assert!((got.position_sigma_m.unwrap() - want.sigma_m).abs() < 1e-6);
    }
    // The fixture holds a corrupted checksum, a truncated line and GSV sentences.
    assert_eq!(counters.bad.checksum_mismatch, 1);
    assert_eq!(counters.bad.no_checksum, 1);
    assert_eq!(counters.bad.total(), 2);
    assert_eq!(counters.fixes, 80);
    eprintln!("largest ENU difference against the script's conversion: {worst:.6} m");
}

#[test]
fn the_gate_stops_on_single_and_on_silence_and_recovers() {
    let (_, fixes, _) = replay();
    let mut gate = PoseGate::new(GateConfig { recover_s: 1.0, ..GateConfig::default() });
    // Step the gate with each fix as it arrives, and every 20 ms in between.
    let mut verdicts: Vec<(u64, Motion)> = Vec::new();
    let mut next = fixes.iter().peekable();
    for now in (0..=9_000_000u64).step_by(20_000) {
        let mut m = None;
        while let Some(f) = next.next_if(|f| f.time_us <= now) {
            m = Some(gate.step(Some(f), f.time_us.max(now)));
        }
        verdicts.push((now, m.unwrap_or_else(|| gate.step(None, now))));
    }
    let at = |t: u64| verdicts.iter().find(|(n, _)| *n == t).unwrap().1;
    // Not before a good fix has lasted recover_s, then allowed while RTK fixed.
    assert!(!at(900_000).is_allowed());
    assert!(at(1_200_000).is_allowed() && at(2_900_000).is_allowed());
    // Float and single hold, saying why.
    assert_eq!(
        at(3_500_000),
        Motion::Hold(HoldReason::FixBelowMinimum { quality: FixQuality::RtkFloat, min: FixQuality::RtkFixed })
    );
    let single = at(4_500_000);
    assert_eq!(
        single,
        Motion::Hold(HoldReason::FixBelowMinimum { quality: FixQuality::Single, min: FixQuality::RtkFixed })
    );
    if let Motion::Hold(r) = single {
        assert_eq!(r.to_string(), "pose fix dropped to single (RTK fixed required)");
    }
    // The stream stops after 4.9 s: stale.
    assert!(matches!(at(5_600_000), Motion::Hold(HoldReason::Stale { .. })), "{:?}", at(5_600_000));
    // Fixed again from 6.0 s; allowed only once it has lasted recover_s.
    assert!(matches!(at(6_500_000), Motion::Hold(HoldReason::Recovering { .. })));
    assert!(!at(6_980_000).is_allowed());
    assert!(at(7_020_000).is_allowed() && at(8_900_000).is_allowed());
    let first_allowed_again = verdicts.iter().find(|(t, m)| *t > 5_000_000 && m.is_allowed()).unwrap().0;
    assert!((7_000_000..=7_020_000).contains(&first_allowed_again), "{first_allowed_again}");
}
