//! The brake hold for the supervisor's safe-state hook: the vehicle's safe state at the root
//! runs on its own OS thread (not a tokio worker: a wedged runtime must not stop the brake
//! frames) after the tree's actors, this one included, have stopped.
//!
//! [`BrakeHold`] owns a blocking bus and a core made with [`crate::actor::FirmwareMemory::core`]
//! (so it resumes within PACMOD's 100 ms timeout) and steps it every period with the safe
//! state raised: while PACMOD is still enabled it brakes at `deadman_brake`, held. If PACMOD
//! has already reverted to manual, it does not re-enable (the safe state never engages).
//!
//! ```ignore
//! impl SafeState for UgvBrakeHold {
//!     fn name(&self) -> &str { "brake-hold" }
//!     fn hold(&self, reset: &OperatorReset) {
//!         let core = self.memory.core(self.cfg.clone(), self.ugv.clone());
//!         match BrakeHold::open_socketcan(core) {
//!             Ok(mut hold) => hold.run(|period| reset.wait_timeout(period)),
//!             Err(e) => tracing::error!(error = %e, "brake hold: no CAN bus"),
//!         }
//!     }
//! }
//! ```

use std::time::{Duration, Instant};

use socketcan::{CanFrame, CanSocket, Socket};

pub use crate::bus::BlockingUdpCan;
use crate::bus::{BusError, Direction, FrameObserver};
use crate::codec::PacmodFrame;
use crate::core::{DbwInputs, DriveByWire};
use crate::sim_pacmod::SimPacmod;

/// A bus used from a plain thread.
pub trait BlockingBus {
    /// Every frame received since the last call, without waiting.
    fn drain(&mut self, now_us: u64) -> Vec<PacmodFrame>;
    /// Send one frame.
    fn send(&mut self, frame: &PacmodFrame, now_us: u64) -> Result<(), BusError>;
}

/// A non-blocking SocketCAN socket. ([`BlockingUdpCan`] is the same over a cannelloni
/// tunnel.)
#[derive(Debug)]
pub struct BlockingSocketCan {
    iface: String,
    socket: CanSocket,
}

impl BlockingSocketCan {
    /// Open `iface` non-blocking.
    pub fn open(iface: &str) -> Result<Self, BusError> {
        let io = |source| BusError::Io { iface: iface.to_owned(), source };
        let socket = CanSocket::open(iface).map_err(io)?;
        socket.set_nonblocking(true).map_err(io)?;
        Ok(Self { iface: iface.to_owned(), socket })
    }
}

impl BlockingBus for BlockingSocketCan {
    fn drain(&mut self, _now_us: u64) -> Vec<PacmodFrame> {
        let mut out = Vec::new();
        // Bounded: a flooded bus must not starve the brake frames.
        for _ in 0..256 {
            match self.socket.read_frame() {
                Ok(frame @ CanFrame::Data(_)) => out.extend(PacmodFrame::from_frame(&frame)),
                Ok(_) => {}
                Err(_) => break,
            }
        }
        out
    }

    fn send(&mut self, frame: &PacmodFrame, _now_us: u64) -> Result<(), BusError> {
        let frame: CanFrame = frame.to_frame();
        self.socket.write_frame(&frame).map_err(|source| BusError::Io { iface: self.iface.clone(), source })
    }
}

/// The simulated PACMOD, for the lock-step simulator and tests.
impl BlockingBus for SimPacmod {
    fn drain(&mut self, now_us: u64) -> Vec<PacmodFrame> {
        self.reports(now_us)
    }

    fn send(&mut self, frame: &PacmodFrame, now_us: u64) -> Result<(), BusError> {
        self.handle_frame(frame, now_us);
        Ok(())
    }
}

/// A blocking bus whose frames are shown to an observer (the flight recorder) as they pass.
pub struct ObservedBus<B> {
    bus: B,
    observer: FrameObserver<PacmodFrame>,
}

impl<B> ObservedBus<B> {
    /// `bus`, its frames shown to `observer`.
    pub fn new(bus: B, observer: FrameObserver<PacmodFrame>) -> Self {
        Self { bus, observer }
    }
}

impl<B: BlockingBus> BlockingBus for ObservedBus<B> {
    fn drain(&mut self, now_us: u64) -> Vec<PacmodFrame> {
        let frames = self.bus.drain(now_us);
        for f in &frames {
            (self.observer)(Direction::Received, f);
        }
        frames
    }

    fn send(&mut self, frame: &PacmodFrame, now_us: u64) -> Result<(), BusError> {
        (self.observer)(Direction::Sent, frame);
        self.bus.send(frame, now_us)
    }
}

/// Brake frames at the command rate until told to stop.
#[derive(Debug)]
pub struct BrakeHold<B> {
    bus: B,
    core: DriveByWire,
}

impl BrakeHold<BlockingSocketCan> {
    /// On the configured SocketCAN interface.
    pub fn open_socketcan(core: DriveByWire) -> Result<Self, BusError> {
        let bus = BlockingSocketCan::open(&core.config().interface)?;
        Ok(Self { bus, core })
    }
}

impl<B: BlockingBus> BrakeHold<B> {
    /// Hold with `core` over `bus`.
    pub fn new(bus: B, core: DriveByWire) -> Self {
        Self { bus, core }
    }

    /// The core (status for logs).
    pub fn core(&self) -> &DriveByWire {
        &self.core
    }

    /// The bus.
    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    /// One period at `now_us`: read, step with the safe state raised, send (frames spaced by
    /// `min_frame_gap_us`, slept on this thread). Send errors are counted, not fatal.
    pub fn period(&mut self, now_us: u64) -> usize {
        let frames = self.bus.drain(now_us);
        let out = self.core.step(now_us, &DbwInputs { frames, safe_state: true, ..DbwInputs::default() });
        let gap = Duration::from_micros(self.core.config().min_frame_gap_us);
        let mut failed = 0;
        for (i, f) in out.iter().enumerate() {
            if i > 0 {
                std::thread::sleep(gap);
            }
            if self.bus.send(f, now_us).is_err() {
                failed += 1;
            }
        }
        self.core.set_bus_error(failed > 0);
        out.len()
    }

    /// Run periods until `wait(period)` returns true (it waits up to `period` for the
    /// operator's reset, as `OperatorReset::wait_timeout` does).
    pub fn run(&mut self, mut wait: impl FnMut(Duration) -> bool) {
        let start = Instant::now();
        let period = Duration::from_micros(self.core.config().period_us());
        loop {
            self.period(start.elapsed().as_micros() as u64);
            if wait(period) {
                return;
            }
        }
    }
}
