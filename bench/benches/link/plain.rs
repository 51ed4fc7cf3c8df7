//! The baseline: the same detections (their `glide-messages` frames) put and subscribed
//! over plain Zenoh between two sessions configured as the link's, without the outbox,
//! the sealing or the acknowledgements.

use std::time::{Duration, Instant};

use glide_bench::Samples;
use glide_link::shell::session::{self, SessionSetup};
use glide_messages::encode_frame;
use tokio::sync::mpsc;
use zenoh::qos::CongestionControl;

use super::vehicles::{free_port, tcp, victim};

/// `send` → the subscriber holds the bytes, for `n` detections one every `pace`.
pub(crate) async fn run(n: u64, warmup: u64, pace: Duration) -> Samples {
    let port = free_port();
    let listen = SessionSetup { listen: vec![tcp(port)], connect: vec![], lease_ms: 1000 };
    let connect = SessionSetup { listen: vec![], connect: vec![tcp(port)], lease_ms: 1000 };
    let rx_session = session::open(&listen).await.unwrap();
    let tx_session = session::open(&connect).await.unwrap();
    let key = "glide/plain/ugv/victim-detection";
    let (tx, mut rx) = mpsc::unbounded_channel();
    let _subscriber = rx_session
        .declare_subscriber(key)
        .callback(move |sample| {
            let _ = tx.send((Instant::now(), sample.payload().to_bytes().len()));
        })
        .await
        .unwrap();
    let publisher =
        tx_session.declare_publisher(key).congestion_control(CongestionControl::Drop).express(true).await.unwrap();
    // Until the sessions see each other.
    loop {
        publisher.put(encode_frame(&victim(0)).unwrap()).await.unwrap();
        if tokio::time::timeout(Duration::from_millis(50), rx.recv()).await.is_ok() {
            break;
        }
    }
    let mut samples = Samples::with_capacity(n as usize);
    for k in 0..warmup + n {
        let frame = encode_frame(&victim(k)).unwrap();
        let t0 = Instant::now();
        publisher.put(frame).await.unwrap();
        let (at, _) = tokio::time::timeout(Duration::from_secs(10), rx.recv()).await.unwrap().unwrap();
        if k >= warmup {
            samples.push(at - t0);
        }
        tokio::time::sleep(pace).await;
    }
    let _ = tx_session.close().await;
    let _ = rx_session.close().await;
    samples
}
