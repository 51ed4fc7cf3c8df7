//! The UDP receiver on loopback: the fixture's packets sent to an ephemeral port come back
//! as one window, a malformed datagram is counted, and a receiver whose thread dies says why.

mod common;

use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::fixture;
use glide_lidar::packet::PacketErrorKind;
use glide_lidar::{Calibration, LidarConfig, LidarReceiver, ReceiverFailure};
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
        LidarReceiver::spawn("127.0.0.1:0".parse().unwrap(), Calibration::vlp32c(), settings, clock, move |frame| {
            let _ = tx.send(frame);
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
    let frame = rx.recv_timeout(Duration::from_secs(30)).expect("a window");
    let (window, obstacles) = (frame.window, frame.obstacles);
    assert_eq!(counters.bad(PacketErrorKind::WrongLength), 1);
    assert_eq!(counters.revolutions.load(Ordering::SeqCst), 1);
    let occupied = window.cells.iter().filter(|&&c| c == CellState::Occupied as u8).count();
    let free = window.cells.iter().filter(|&&c| c == CellState::Free as u8).count();
    assert!(occupied >= 20 && free >= 150, "{occupied} occupied, {free} free");
    assert!(obstacles.points.len() > 1000 && obstacles.captured_us.is_some());
    // Every return of the revolution, ground included, is in the frame for the point cloud.
    assert!(frame.points.len() >= obstacles.points.len(), "{} < {}", frame.points.len(), obstacles.points.len());
    receiver.stop();
}

#[test]
fn a_receiver_whose_thread_panics_reports_why() {
    let f = fixture();
    let epoch = Instant::now();
    let clock = move || epoch.elapsed().as_micros() as u64 + 10_000_000;
    let mut settings = LidarConfig::default().settings(0.5);
    settings.mount.z_m = f.sensor().z;
    let mut receiver =
        LidarReceiver::spawn("127.0.0.1:0".parse().unwrap(), Calibration::vlp32c(), settings, clock, |_| {
            panic!("the consumer of the frames broke")
        })
        .unwrap();
    assert_eq!(receiver.failure(), None, "a receiver waiting for packets is alive");
    assert!(receiver.pose_sink().push(clock(), f.vehicle()));
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = receiver.local_addr();
    let counters = receiver.counters();
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut sent = 0;
    let mut failure = None;
    'sending: for batch in f.packets.chunks(16) {
        for p in batch {
            let _ = sender.send_to(p, to);
        }
        sent += batch.len() as u64;
        while counters.packets.load(Ordering::SeqCst) < sent {
            failure = receiver.failure();
            if failure.is_some() {
                break 'sending;
            }
            assert!(Instant::now() < deadline, "the receiver neither delivered nor died");
            std::thread::yield_now();
        }
    }
    // The revolution closes on the last packet at the latest: wait for the thread to end.
    while failure.is_none() {
        assert!(Instant::now() < deadline, "the receiver's thread did not end");
        std::thread::yield_now();
        failure = receiver.failure();
    }
    assert_eq!(failure, Some(ReceiverFailure::Panicked("the consumer of the frames broke".into())));
    assert_eq!(receiver.failure(), None, "reported once");
    receiver.stop();
}
