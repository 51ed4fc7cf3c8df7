//! NMEA-0183 on a serial device (RS-232 / USB-serial receivers), through the `serialport`
//! crate built without libudev.

use std::io::Read;
use std::sync::atomic::Ordering;
use std::sync::Arc;

use glide_params::Datum;
use glide_runtime::clock::monotonic_us;

use super::nmea_stream::NmeaStream;
use super::{SourceError, SourceHandle, SourceStats, POLL_STOP};
use crate::config::PoseSourceConfig;
use crate::fix::PoseFix;

/// Open `cfg.device` at `cfg.baud` (8N1, no flow control) and start the source.
pub fn spawn_nmea_serial(
    cfg: &PoseSourceConfig,
    datum: &Datum,
    on_fix: impl Fn(PoseFix) + Send + 'static,
) -> Result<SourceHandle, SourceError> {
    let mut port = serialport::new(&cfg.device, cfg.baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(POLL_STOP)
        .open_native()
        .map_err(|e| SourceError::Serial { device: cfg.device.clone(), baud: cfg.baud, detail: e.to_string() })?;
    let stats = Arc::new(SourceStats::default());
    let mut stream = NmeaStream::new(cfg, datum, stats.clone(), Box::new(on_fix));
    let thread_stats = stats.clone();
    SourceHandle::spawn("pose-nmea-serial", stats, None, move |stop| {
        let mut buf = [0u8; 1024];
        while !stop.load(Ordering::Relaxed) {
            match port.read(&mut buf) {
                Ok(0) => std::thread::sleep(POLL_STOP),
                Ok(n) => stream.feed(&buf[..n], monotonic_us(), false),
                Err(e) if matches!(e.kind(), std::io::ErrorKind::TimedOut | std::io::ErrorKind::Interrupted) => {}
                Err(_) => {
                    // A USB receiver unplugged: count it and keep trying, slowly.
                    thread_stats.count_io_error();
                    std::thread::sleep(POLL_STOP);
                }
            }
        }
    })
}
