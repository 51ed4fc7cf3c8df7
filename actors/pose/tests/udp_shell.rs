//! The NMEA shells on real I/O: datagrams on loopback, and a pseudo-terminal standing in
//! for a serial receiver. Each waits on the fixes' channel with a generous deadline (a
//! liveness bound, not a speed claim); nothing sleeps to wait.

use std::io::Write;
use std::net::UdpSocket;
use std::sync::mpsc;
use std::time::Duration;

use glide_params::Datum;
use glide_pose::emit::{EmitInput, NmeaEmitter};
use glide_pose::shell::serial::spawn_nmea_serial;
use glide_pose::shell::udp::spawn_nmea_udp;
use glide_pose::{AntennaOffset, FixQuality, HeadingOrigin, PoseSourceConfig, SourceKind};

const DEADLINE: Duration = Duration::from_secs(30);

fn epoch(k: u32) -> EmitInput {
    EmitInput {
        utc_ms: 43_200_000 + k * 100,
        date: (2026, 6, 7),
        body_enu_m: [12.0 + 0.15 * f64::from(k), -3.0, 0.2],
        yaw_rad: 0.0,
        speed_mps: 1.5,
        quality: FixQuality::RtkFixed,
        satellites: 15,
        hdop: 0.6,
    }
}

#[test]
fn udp_datagrams_become_fixes_and_bad_lines_are_counted() {
    let datum = Datum::default();
    let antenna = AntennaOffset { forward_m: 0.5, left_m: 0.0, up_m: 1.2 };
    let cfg = PoseSourceConfig { kind: SourceKind::NmeaUdp, bind: "127.0.0.1:0".into(), antenna, ..Default::default() };
    let (tx, rx) = mpsc::channel();
    let source = spawn_nmea_udp(&cfg, &datum, move |f| {
        let _ = tx.send(f);
    })
    .unwrap();
    let to = source.local_addr().unwrap();
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let emitter = NmeaEmitter::new(&datum, antenna);
    // One datagram per epoch, like most receivers; a corrupted line in the first.
    let mut fixes = Vec::new();
    for k in 0..5 {
        let mut text = String::new();
        if k == 0 {
            text.push_str("$GPGGA,120000.00,3252.8060000,N,11714.0400000,W,4,15,0.6,100.0,M,0.0,M,,*00\r\n");
        }
        for s in emitter.epoch(&epoch(k)) {
            text.push_str(&s);
            text.push_str("\r\n");
        }
        sender.send_to(text.as_bytes(), to).unwrap();
        // Each epoch completes within its datagram (the first at its RMC, before the core
        // has seen that the stream carries a heading): wait for it before sending the next.
        fixes.push(rx.recv_timeout(DEADLINE).expect("a fix from the UDP source"));
    }
    assert_eq!(fixes.len(), 5);
    assert_eq!(fixes[0].heading_origin, HeadingOrigin::None);
    let last = fixes.last().unwrap();
    let want = epoch(4).body_enu_m;
    assert!((last.pose.x - want[0]).abs() < 1e-3 && (last.pose.y - want[1]).abs() < 1e-3, "{last:?}");
    assert_eq!((last.quality, last.heading_origin), (FixQuality::RtkFixed, HeadingOrigin::TrueHeading));
    let stats = source.stats().snapshot();
    assert_eq!(stats.nmea.bad.checksum_mismatch, 1);
    assert_eq!(stats.nmea.sentences, 15);
    assert_eq!(stats.nmea.fixes, 5);
    source.stop();
}

#[test]
fn a_serial_device_streams_fixes() {
    let (mut master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
    let device = serialport::SerialPort::name(&slave).expect("the pty's path");
    let datum = Datum::default();
    let cfg = PoseSourceConfig { kind: SourceKind::NmeaSerial, device, baud: 115_200, ..Default::default() };
    let (tx, rx) = mpsc::channel();
    let source = spawn_nmea_serial(&cfg, &datum, move |f| {
        let _ = tx.send(f);
    })
    .unwrap();
    let emitter = NmeaEmitter::new(&datum, AntennaOffset::default());
    let mut got = Vec::new();
    for k in 0..4 {
        for s in emitter.epoch(&epoch(k)) {
            // Split mid-line, as a serial read would.
            let (a, b) = s.split_at(s.len() / 2);
            master.write_all(a.as_bytes()).unwrap();
            master.write_all(b.as_bytes()).unwrap();
            master.write_all(b"\r\n").unwrap();
        }
        master.flush().unwrap();
        got.push(rx.recv_timeout(DEADLINE).expect("a fix from the serial source"));
    }
    let last = got.last().unwrap();
    assert!((last.pose.x - epoch(3).body_enu_m[0]).abs() < 1e-3, "{last:?}");
    assert_eq!(source.stats().snapshot().nmea.bad.total(), 0);
    drop(slave);
    source.stop();
}
