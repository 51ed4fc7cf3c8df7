//! The UDP receiver: a socket on its own thread feeding the [`LidarPipeline`], handing each
//! revolution's [`LidarFrame`] to a callback.
//!
//! A plain std socket and one thread, not tokio: the work per packet is a few microseconds
//! of decoding and the socket blocks between packets, so the receiver waits on the kernel,
//! never polls. Poses come in over a channel drained before each packet. Dropping the
//! receiver (or [`LidarReceiver::stop`]) wakes the thread with an empty datagram and joins it.
//! A thread that ends by itself — the socket failed, or the callback panicked — is seen by
//! [`LidarReceiver::failure`], which says why, so the owner can fail and be restarted.

use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use glide_messages::Pose2;

use crate::calibration::Calibration;
use crate::packet::{PacketErrorKind, PACKET_LEN};
use crate::pipeline::{LidarFrame, LidarPipeline, PipelineSettings};

/// The receiver's counters, readable from any thread while it runs.
#[derive(Debug, Default)]
pub struct LidarCounters {
    /// Datagrams received.
    pub packets: AtomicU64,
    /// Datagrams refused, by [`PacketErrorKind::index`].
    pub bad_packets: [AtomicU64; PacketErrorKind::ALL.len()],
    /// Revolutions handed to the callback.
    pub revolutions: AtomicU64,
    /// Revolutions dropped for want of a pose.
    pub revolutions_without_pose: AtomicU64,
}

impl LidarCounters {
    /// Datagrams refused for `kind`.
    pub fn bad(&self, kind: PacketErrorKind) -> u64 {
        self.bad_packets[kind.index()].load(Ordering::Relaxed)
    }
}

/// Hands the vehicle's poses to a running receiver.
#[derive(Debug, Clone)]
pub struct PoseSink(Sender<(u64, Pose2)>);

impl PoseSink {
    /// The vehicle's pose at `t_us` on the clock the receiver was given; `false` once the
    /// receiver has stopped.
    pub fn push(&self, t_us: u64, pose: Pose2) -> bool {
        self.0.send((t_us, pose)).is_ok()
    }
}

/// A running UDP receiver.
#[derive(Debug)]
pub struct LidarReceiver {
    local: SocketAddr,
    counters: Arc<LidarCounters>,
    poses: PoseSink,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), String>>>,
}

/// Why a receiver thread ended by itself.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReceiverFailure {
    /// The socket failed.
    #[error("the LiDAR socket failed: {0}")]
    Socket(String),
    /// The thread panicked (in the pipeline or the frame callback).
    #[error("the LiDAR receiver thread panicked: {0}")]
    Panicked(String),
}

impl LidarReceiver {
    /// Bind `bind` and start receiving. `clock()` is the vehicle's monotonic clock in
    /// microseconds (the poses' clock); `on_frame` is called on the receiver's thread once
    /// per revolution.
    pub fn spawn<C, F>(
        bind: SocketAddr,
        calibration: Calibration,
        settings: PipelineSettings,
        clock: C,
        on_frame: F,
    ) -> io::Result<Self>
    where
        C: Fn() -> u64 + Send + 'static,
        F: FnMut(LidarFrame) + Send + 'static,
    {
        let socket = UdpSocket::bind(bind)?;
        // A backstop for a lost wake-up datagram; packets arrive every 0.7 ms.
        socket.set_read_timeout(Some(Duration::from_secs(1)))?;
        let local = socket.local_addr()?;
        let counters = Arc::new(LidarCounters::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = mpsc::channel();
        let pipeline = LidarPipeline::new(calibration, settings);
        let thread = {
            let (counters, stop) = (Arc::clone(&counters), Arc::clone(&stop));
            std::thread::Builder::new()
                .name("lidar-rx".into())
                .spawn(move || run(socket, pipeline, rx, clock, on_frame, &counters, &stop))?
        };
        Ok(Self { local, counters, poses: PoseSink(tx), stop, thread: Some(thread) })
    }

    /// The address it is bound to (the port chosen when the configured one was 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Its counters.
    pub fn counters(&self) -> Arc<LidarCounters> {
        Arc::clone(&self.counters)
    }

    /// Where to send the vehicle's poses.
    pub fn pose_sink(&self) -> PoseSink {
        self.poses.clone()
    }

    /// Why the thread has ended, if it ended by itself (not asked to stop): the socket's
    /// error, or the panic's message. Once it has answered, the receiver is stopped.
    pub fn failure(&mut self) -> Option<ReceiverFailure> {
        if !self.thread.as_ref().is_some_and(JoinHandle::is_finished) {
            return None;
        }
        let joined = self.thread.take()?.join();
        Some(match joined {
            Ok(Err(e)) => ReceiverFailure::Socket(e),
            Ok(Ok(())) => ReceiverFailure::Socket("the receive loop ended".into()),
            Err(panic) => ReceiverFailure::Panicked(
                panic
                    .downcast_ref::<&str>()
                    .map(|s| (*s).to_owned())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a non-text panic payload".into()),
            ),
        })
    }

    /// Stop the thread and wait for it.
    pub fn stop(mut self) {
        self.shut_down();
    }

    fn shut_down(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        let mut wake = self.local;
        if wake.ip().is_unspecified() {
            wake.set_ip(if wake.is_ipv4() { [127, 0, 0, 1].into() } else { std::net::Ipv6Addr::LOCALHOST.into() });
        }
        let any: SocketAddr =
            if wake.is_ipv4() { ([0, 0, 0, 0], 0).into() } else { (std::net::Ipv6Addr::UNSPECIFIED, 0).into() };
        if let Ok(s) = UdpSocket::bind(any) {
            let _ = s.send_to(&[], wake);
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LidarReceiver {
    fn drop(&mut self) {
        self.shut_down();
    }
}

fn run<C, F>(
    socket: UdpSocket,
    mut pipeline: LidarPipeline,
    poses: Receiver<(u64, Pose2)>,
    clock: C,
    mut on_frame: F,
    counters: &LidarCounters,
    stop: &AtomicBool,
) -> Result<(), String>
where
    C: Fn() -> u64,
    F: FnMut(LidarFrame),
{
    // One byte more than a packet, so an oversized datagram reads as the wrong length.
    let mut buf = [0u8; PACKET_LEN + 1];
    while !stop.load(Ordering::SeqCst) {
        let n = match socket.recv(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                continue
            }
            Err(_) if stop.load(Ordering::SeqCst) => break,
            Err(e) => return Err(e.to_string()),
        };
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let arrival = clock();
        while let Ok((t, pose)) = poses.try_recv() {
            pipeline.on_pose(t, pose);
        }
        counters.packets.fetch_add(1, Ordering::Relaxed);
        match pipeline.on_packet(&buf[..n], arrival) {
            Ok(Some(frame)) => {
                counters.revolutions.fetch_add(1, Ordering::Relaxed);
                on_frame(frame);
            }
            Ok(None) => {}
            Err(e) => {
                counters.bad_packets[e.kind().index()].fetch_add(1, Ordering::Relaxed);
            }
        }
        counters.revolutions_without_pose.store(pipeline.counters().revolutions_without_pose, Ordering::Relaxed);
    }
    Ok(())
}
