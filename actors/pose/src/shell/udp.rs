//! NMEA-0183 over UDP: one or more sentences per datagram (receivers' Ethernet ports, the
//! live simulator).

use std::net::UdpSocket;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use glide_params::Datum;
use glide_runtime::clock::monotonic_us;

use super::nmea_stream::NmeaStream;
use super::{SourceError, SourceHandle, SourceStats, POLL_STOP};
use crate::config::PoseSourceConfig;
use crate::fix::PoseFix;

/// The largest datagram read; a longer one is truncated by the system (and its last line
/// then fails its checksum and is counted).
const MAX_DATAGRAM: usize = 65_507;

/// Bind `cfg.bind` and start the source: every fix goes to `on_fix`, on the source's thread.
pub fn spawn_nmea_udp(
    cfg: &PoseSourceConfig,
    datum: &Datum,
    on_fix: impl Fn(PoseFix) + Send + 'static,
) -> Result<SourceHandle, SourceError> {
    let bind_err = |source| SourceError::Bind { addr: cfg.bind.clone(), source };
    let socket = UdpSocket::bind(&cfg.bind).map_err(bind_err)?;
    socket.set_read_timeout(Some(POLL_STOP)).map_err(bind_err)?;
    let local = socket.local_addr().map_err(bind_err)?;
    let stats = Arc::new(SourceStats::default());
    let mut stream = NmeaStream::new(cfg, datum, stats.clone(), Box::new(on_fix));
    let thread_stats = stats.clone();
    SourceHandle::spawn("pose-nmea-udp", stats, Some(local), move |stop| {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        while !stop.load(Ordering::Relaxed) {
            match socket.recv_from(&mut buf) {
                Ok((n, _)) => stream.feed(&buf[..n], monotonic_us(), true),
                Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
                Err(_) => thread_stats.count_io_error(),
            }
        }
    })
}
