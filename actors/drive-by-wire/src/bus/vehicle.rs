//! The bus the actor is built with: SocketCAN, a cannelloni tunnel (UDP) or the simulated
//! PACMOD, behind one type, with the candump log the config asks for.

use std::fs::OpenOptions;
use std::io::{self, BufWriter, Write};

use super::{BusError, CanBus, LoggedBus, SocketCanBus, UdpCanBus};
use crate::codec::PacmodFrame;
use crate::config::DriveByWireConfig;
use crate::sim_pacmod::{SimPacmod, SimPacmodBus};

/// The real bus, a tunnel to one, or the simulated one (`glide run --simulate`), carrying
/// codec frames.
#[derive(Debug)]
pub enum DbwBus {
    /// SocketCAN.
    Real(SocketCanBus),
    /// A cannelloni tunnel (`can_over_udp`): to a gateway on the real bus, or to the
    /// simulated PACMOD of another process.
    Udp(UdpCanBus),
    /// The simulated PACMOD.
    Simulated(SimPacmodBus),
}

impl CanBus for DbwBus {
    type Frame = PacmodFrame;

    fn interface(&self) -> &str {
        match self {
            DbwBus::Real(b) => b.interface(),
            DbwBus::Udp(b) => b.interface(),
            DbwBus::Simulated(b) => b.interface(),
        }
    }

    async fn send(&mut self, frame: &PacmodFrame) -> Result<(), BusError> {
        match self {
            DbwBus::Real(b) => b.send(&frame.to_frame()).await,
            DbwBus::Udp(b) => b.send(frame).await,
            DbwBus::Simulated(b) => b.send(frame).await,
        }
    }

    async fn recv(&mut self) -> Result<PacmodFrame, BusError> {
        match self {
            DbwBus::Real(b) => loop {
                // Extended-id traffic from other nodes is not PACMOD's: skip it.
                if let Ok(f) = PacmodFrame::from_frame(&b.recv().await?) {
                    return Ok(f);
                }
            },
            // Frames not PACMOD's are skipped by the decoder.
            DbwBus::Udp(b) => b.recv().await,
            DbwBus::Simulated(b) => b.recv().await,
        }
    }
}

/// What the actor runs on: [`DbwBus`] with every frame logged (to `candump_log`, or nowhere).
pub type VehicleBus = LoggedBus<DbwBus, Box<dyn Write + Send>>;

/// Why the bus could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenBusError {
    /// The CAN interface.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// The candump log file.
    #[error("candump log {path}: {source}")]
    Log {
        /// The configured path.
        path: String,
        /// The error.
        #[source]
        source: io::Error,
    },
}

/// Wrap `simulated` when given, else open the cannelloni tunnel when `cfg.can_over_udp` is
/// set (call within a tokio runtime), else the SocketCAN `interface`; log to
/// `cfg.candump_log` (appending) when set.
pub fn open_bus(cfg: &DriveByWireConfig, simulated: Option<SimPacmod>) -> Result<VehicleBus, OpenBusError> {
    let bus = match (simulated, &cfg.can_over_udp) {
        (Some(sim), _) => DbwBus::Simulated(SimPacmodBus::new(sim)),
        (None, Some(udp)) => DbwBus::Udp(UdpCanBus::from_config(udp)?),
        (None, None) => DbwBus::Real(SocketCanBus::open(&cfg.interface)?),
    };
    let out: Box<dyn Write + Send> = match &cfg.candump_log {
        Some(path) => {
            let file = OpenOptions::new()
                .create(true)
                .append(true)
                .open(path)
                .map_err(|source| OpenBusError::Log { path: path.clone(), source })?;
            Box::new(BufWriter::new(file))
        }
        None => Box::new(io::sink()),
    };
    Ok(LoggedBus::new(bus, out))
}
