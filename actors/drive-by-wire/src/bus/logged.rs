//! A bus that writes every frame it sends and receives to a candump log, and shows each to
//! an observer (the flight recorder) when one is given.

use std::io::Write;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use super::{BusError, CanBus, CandumpWriter};

/// Which way a frame crossed the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Sent by this node.
    Sent,
    /// Received from the bus.
    Received,
}

/// Sees every frame a [`LoggedBus`] carries, as it passes; it must not block.
pub type FrameObserver<F> = Arc<dyn Fn(Direction, &F) + Send + Sync>;

/// Wraps a [`CanBus`]; every frame through it is logged with wall-clock time (as candump
/// stamps) and shown to the observer, if any. A failing log never stops the bus: the error
/// is counted and logged once.
pub struct LoggedBus<B: CanBus, W: Write> {
    inner: B,
    log: CandumpWriter<W>,
    log_errors: u64,
    observer: Option<FrameObserver<B::Frame>>,
}

impl<B: CanBus + std::fmt::Debug, W: Write> std::fmt::Debug for LoggedBus<B, W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoggedBus")
            .field("inner", &self.inner)
            .field("log_errors", &self.log_errors)
            .field("observed", &self.observer.is_some())
            .finish_non_exhaustive()
    }
}

impl<B: CanBus, W: Write + Send> LoggedBus<B, W> {
    /// Log `inner`'s frames to `out`.
    pub fn new(inner: B, out: W) -> Self {
        let log = CandumpWriter::new(out, inner.interface());
        Self { inner, log, log_errors: 0, observer: None }
    }

    /// The same bus, showing every frame to `observer` too.
    pub fn observed(mut self, observer: FrameObserver<B::Frame>) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Log lines that could not be written.
    pub fn log_errors(&self) -> u64 {
        self.log_errors
    }

    /// The wrapped bus.
    pub fn inner_mut(&mut self) -> &mut B {
        &mut self.inner
    }

    /// Flush the log and return its writer.
    pub fn into_parts(mut self) -> (B, W) {
        let _ = self.log.flush();
        (self.inner, self.log.into_inner())
    }

    fn record(&mut self, direction: Direction, frame: &B::Frame) {
        if let Some(observe) = &self.observer {
            observe(direction, frame);
        }
        let t_us = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_micros() as u64);
        // Flushed line by line: the log matters most when the process is about to die.
        if let Err(e) = self.log.write(t_us, frame).and_then(|()| self.log.flush()) {
            if self.log_errors == 0 {
                tracing::warn!(error = %e, "candump log write failed");
            }
            self.log_errors += 1;
        }
    }
}

impl<B: CanBus, W: Write + Send> CanBus for LoggedBus<B, W> {
    type Frame = B::Frame;

    fn interface(&self) -> &str {
        self.inner.interface()
    }

    async fn send(&mut self, frame: &Self::Frame) -> Result<(), BusError> {
        self.record(Direction::Sent, frame);
        self.inner.send(frame).await
    }

    async fn recv(&mut self) -> Result<Self::Frame, BusError> {
        let frame = self.inner.recv().await?;
        self.record(Direction::Received, &frame);
        Ok(frame)
    }
}
