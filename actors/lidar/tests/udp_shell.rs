//! The UDP receiver on loopback: the fixture's packets sent to an ephemeral port come back
//! as one window, and a malformed datagram is counted.

mod common;

use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::fixture;
use glide_lidar::packet::PacketErrorKind;
use glide_lidar::{Calibration, LidarConfig, LidarReceiver};
use glide_messages::grid::CellState;

#[test]
fn packets_over_udp_become_a_window() {
    let f = fixture();
    let epoch = Instant::now();
    let clock = move || epoch.elapsed().as_micros() as u64 + 10_000_000;
    let mut settings = LidarConfig::default().settings(0.5);
    settings.mount.z_m = f.sensor().z;
    let (tx, rx) = mpsc::channel();
    let receiver =
        LidarReceiver::spawn("127.0.0.1:0".parse().unwrap(), Calibration::vlp32c(), settings, clock, move |w, o| {
            let _ = tx.send((w, o));
        })
        .unwrap();
    let counters = receiver.counters();
    // The pose, stamped on the receiver's clock just before the packets go out.
    assert!(receiver.pose_sink().push(clock(), f.vehicle()));
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = receiver.local_addr();
    sender.send_to(&[0u8; 100], to).unwrap();
    // In batches that fit the socket's receive buffer, each acknowledged by the packet
    // counter before the next goes (loopback drops what overflows the buffer).
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut sent = 1;
    for batch in f.packets.chunks(16) {
        for p in batch {
            sender.send_to(p, to).unwrap();
        }
        sent += batch.len() as u64;
        while counters.packets.load(Ordering::SeqCst) < sent {
            assert!(Instant::now() < deadline, "receiver stalled at {:?}", counters.packets);
            std::thread::yield_now();
        }
    }
    let (window, obstacles) = rx.recv_timeout(Duration::from_secs(30)).expect("a window");
    assert_eq!(counters.bad(PacketErrorKind::WrongLength), 1);
    assert_eq!(counters.revolutions.load(Ordering::SeqCst), 1);
    let occupied = window.cells.iter().filter(|&&c| c == CellState::Occupied as u8).count();
    let free = window.cells.iter().filter(|&&c| c == CellState::Free as u8).count();
    assert!(occupied >= 20 && free >= 150, "{occupied} occupied, {free} free");
    assert!(obstacles.points.len() > 1000 && obstacles.captured_us.is_some());
    receiver.stop();
}
