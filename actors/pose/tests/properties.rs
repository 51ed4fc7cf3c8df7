//! Property tests: the parser never panics on any input and counts what it rejects; the
//! emitter's sentences parse back to the pose they were made from; the gate never allows
//! motion on a stale or below-minimum fix.

use std::f64::consts::PI;

use glide_messages::Pose2;
use glide_params::Datum;
use glide_pose::emit::{EmitInput, NmeaEmitter};
use glide_pose::nmea::{parse_line, Sentence, ThsMode};
use glide_pose::{
    AntennaOffset, FixQuality, GateConfig, HeadingOrigin, LineSplitter, PoseFix, PoseGate, PoseSourceConfig,
    PoseSourceCore,
};
use proptest::prelude::*;

fn quality() -> impl Strategy<Value = FixQuality> {
    proptest::sample::select(FixQuality::ALL.to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic_and_are_counted(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_line(&bytes);
        let mut core = PoseSourceCore::new(&PoseSourceConfig::default(), &Datum::default());
        let mut split = LineSplitter::new(256);
        let mut lines = 0u64;
        split.push(&bytes, |p| { if let glide_pose::lines::Piece::Line(l) = p { lines += 1; core.on_line(l, 0); } });
        let c = core.counters();
        prop_assert_eq!(c.sentences + c.bad.total(), lines);
    }

    #[test]
    fn nmea_shaped_strings_never_panic(body in "[A-Z]{5},[0-9A-Z.,*-]{0,90}", sum in any::<u8>(), fix_sum in any::<bool>()) {
        let cs = if fix_sum { glide_pose::nmea::checksum(body.as_bytes()) } else { sum };
        let line = format!("${body}*{cs:02X}");
        let _ = parse_line(line.as_bytes());
        let gga = format!("GPGGA,{}", &body[6..]);
        let line = format!("${gga}*{:02X}", glide_pose::nmea::checksum(gga.as_bytes()));
        let _ = parse_line(line.as_bytes());
    }

    #[test]
    fn emitted_epochs_parse_back_to_their_pose(
        x in -2000.0f64..2000.0, y in -2000.0f64..2000.0, z in -20.0f64..50.0,
        yaw in -PI..PI, v in 0.0f64..20.0, q in quality(),
        fwd in -2.0f64..2.0, left in -1.0f64..1.0, up in 0.0f64..3.0,
        ms in 0u32..86_400_000,
    ) {
        let datum = Datum::default();
        let antenna = AntennaOffset { forward_m: fwd, left_m: left, up_m: up };
        let emitter = NmeaEmitter::new(&datum, antenna);
        let input = EmitInput {
            utc_ms: ms, date: (2026, 6, 7), body_enu_m: [x, y, z], yaw_rad: yaw, speed_mps: v,
            quality: q, satellites: 12, hdop: 0.8,
        };
        let cfg = PoseSourceConfig { antenna, ..PoseSourceConfig::default() };
        let mut core = PoseSourceCore::new(&cfg, &datum);
        let mut fixes = Vec::new();
        // Two epochs: the first tells the core which sentences the stream carries.
        for (k, t) in [(0, 1000), (100, 101_000)] {
            for s in emitter.epoch(&EmitInput { utc_ms: ms + k, ..input }) {
                prop_assert!(parse_line(s.as_bytes()).is_ok(), "{}", s);
                fixes.extend(core.on_line(s.as_bytes(), t));
            }
        }
        fixes.extend(core.flush());
        // An invalid fix is still written with a position: it is a quality, not a gap.
        prop_assert_eq!(fixes.len(), 2);
        let f = fixes[1];
        prop_assert_eq!(f.heading_origin, HeadingOrigin::TrueHeading);
        prop_assert_eq!(f.quality, q);
        // 1e-7 arc minutes is 0.2 mm; millimetre heights; headings to 0.001°, which the lever
        // arm (≤ 2.3 m) turns into < 0.05 mm.
        prop_assert!((f.pose.x - x).abs() < 1e-3 && (f.pose.y - y).abs() < 1e-3, "{:?} vs {x}, {y}", f.pose);
        prop_assert!((f.z_m - z).abs() < 2e-3, "{} vs {z}", f.z_m);
        let dyaw = glide_pose::enu::wrap_pi(f.pose.heading_rad - yaw);
        prop_assert!(dyaw.abs() < 1e-4, "{} vs {yaw}", f.pose.heading_rad);
        if q != FixQuality::Invalid {
            prop_assert!((f.speed_mps.unwrap() - v).abs() < 1e-3);
        }
    }

    #[test]
    fn the_gate_never_allows_a_stale_or_below_minimum_fix(
        steps in proptest::collection::vec((quality(), 0u64..1_500_000, any::<bool>(), proptest::option::of(0.0f64..1.0)), 1..60),
        min in quality(), sigma_max in proptest::option::of(0.01f64..0.5), recover in 0.0f64..1.0,
    ) {
        prop_assume!(min != FixQuality::Invalid);
        let cfg = GateConfig { min_fix: min, max_position_sigma_m: sigma_max, recover_s: recover, ..GateConfig::default() };
        let max_age_us = (cfg.max_age_s * 1e6) as u64;
        let mut gate = PoseGate::new(cfg);
        let mut now = 0u64;
        let mut latest: Option<PoseFix> = None;
        for (q, dt, arrives, sigma) in steps {
            now += dt;
            let fix = PoseFix {
                pose: Pose2::new(0.0, 0.0, 0.0), z_m: 0.0, speed_mps: None, quality: q,
                position_sigma_m: sigma, time_us: now, heading_time_us: Some(now),
                heading_origin: HeadingOrigin::TrueHeading,
            };
            let m = if arrives { latest = Some(fix); gate.step(Some(&fix), now) } else { gate.step(None, now) };
            if m.is_allowed() {
                let l = latest.expect("allowed without any fix");
                prop_assert!(now - l.time_us <= max_age_us, "allowed a fix {} µs old", now - l.time_us);
                let sigma_ok = matches!((sigma_max, l.position_sigma_m), (Some(m), Some(s)) if s <= m);
                prop_assert!(l.quality != FixQuality::Invalid && (l.quality >= min || sigma_ok),
                    "allowed {:?} (min {:?})", l.quality, min);
            }
        }
    }
}

#[test]
fn talkers_and_the_heading_sentences_are_accepted() {
    let e = NmeaEmitter::new(&Datum::default(), AntennaOffset::default());
    for talker in ["GP", "GN", "GL", "GA", "GB", "IN"] {
        let e = e.clone().with_talker(talker);
        assert!(matches!(parse_line(e.hdt(12.5).as_bytes()), Ok(Sentence::Heading(h)) if h.heading_deg == 12.5));
        assert!(matches!(parse_line(e.ths(270.0, ThsMode::Autonomous).as_bytes()), Ok(Sentence::Heading(_))));
        assert!(
            matches!(parse_line(e.gst(1000, 0.05).as_bytes()), Ok(Sentence::Gst(g)) if (g.horizontal_sigma_m().unwrap() - 0.0707).abs() < 1e-3)
        );
    }
}

#[test]
fn a_stale_true_heading_falls_back_to_the_course_while_moving() {
    let datum = Datum::default();
    let e = NmeaEmitter::new(&datum, AntennaOffset::default());
    let mut core = PoseSourceCore::new(&PoseSourceConfig::default(), &datum);
    let input = |ms: u32, v: f64| EmitInput {
        utc_ms: ms,
        date: (2026, 6, 7),
        body_enu_m: [0.0, 0.0, 0.0],
        yaw_rad: 0.0,
        speed_mps: v,
        quality: FixQuality::RtkFixed,
        satellites: 12,
        hdop: 0.8,
    };
    // One epoch with a true heading of 90° (east) at t = 0.
    for s in e.epoch(&input(0, 2.0)) {
        core.on_line(s.as_bytes(), 0);
    }
    // 1.5 s later (the heading is older than max_heading_age_s) only GGA and RMC (course 0°,
    // north) at 2 m/s: the course stands in.
    let [gga, _, _] = e.epoch(&input(1500, 2.0));
    let rmc = e.rmc(1500, (2026, 6, 7), 32.8801, -117.234, 2.0, 0.0, true);
    let mut out = core.on_line(gga.as_bytes(), 1_500_000);
    out.extend(core.on_line(rmc.as_bytes(), 1_500_500));
    out.extend(core.flush());
    let f = out.last().unwrap();
    assert_eq!(f.heading_origin, HeadingOrigin::Course);
    assert!((f.pose.heading_rad - PI / 2.0).abs() < 1e-9);
    assert_eq!(f.heading_time_us, Some(1_500_000));
}
