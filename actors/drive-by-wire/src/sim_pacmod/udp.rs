//! The simulated PACMOD at the far end of a cannelloni tunnel: what a drive-by-wire actor in
//! another process, on a [`UdpCanBus`], talks to in place of the cart.
//!
//! [`serve_udp`] takes a bus already opened (so the caller learns a bind error, or the port
//! picked for port 0, before serving) and a [`SharedPacmod`]: every frame arriving from the
//! bus's peer goes to [`super::SimPacmod::handle_frame`], and whenever reports are due they go
//! to the peer, batched into as few datagrams as fit. Time is the [`SharedPacmod`]'s clock, the
//! one every other user of that PACMOD (the live world, the brake hold) steps it with.
//!
//! The peer may be absent (reports go out into nothing) and may restart on the same address
//! (it is heard again at once): the bus is not `connect`ed, so neither is an error.

use std::convert::Infallible;
use std::time::{Duration, Instant};

use crate::actor::SharedPacmod;
use crate::bus::{BusError, CanBus, UdpCanBus};

/// Least time between two warnings about failed sends.
const WARN_EVERY: Duration = Duration::from_secs(1);

/// Serve `pacmod` over `bus` until the socket fails (it never returns `Ok`). A failed send
/// (the network is down) is logged, at most once a second, and the next reports try again.
///
/// ```no_run
/// # async fn demo() -> Result<(), glide_drive_by_wire::bus::BusError> {
/// use glide_drive_by_wire::actor::SharedPacmod;
/// use glide_drive_by_wire::bus::UdpCanBus;
/// use glide_drive_by_wire::sim_pacmod::serve_udp;
///
/// let pacmod = SharedPacmod::new();
/// let bus = UdpCanBus::open("127.0.0.1:20001".parse().unwrap(), "127.0.0.1:20000".parse().unwrap())?;
/// tokio::spawn(serve_udp(pacmod.clone(), bus));
/// # Ok(()) }
/// ```
pub async fn serve_udp(pacmod: SharedPacmod, mut bus: UdpCanBus) -> Result<Infallible, BusError> {
    let mut last_warn: Option<Instant> = None;
    loop {
        let due = pacmod.start() + Duration::from_micros(pacmod.lock().next_report_us());
        tokio::select! {
            biased;
            _ = tokio::time::sleep_until(due) => {
                let now = pacmod.now_us();
                let reports = pacmod.lock().reports(now);
                if let Err(error) = bus.send_all(&reports).await {
                    if last_warn.is_none_or(|t| t.elapsed() >= WARN_EVERY) {
                        last_warn = Some(Instant::now());
                        tracing::warn!(%error, "simulated PACMOD: reports not sent");
                    }
                }
            }
            // Cancel-safe: a frame not taken when the reports fall due waits in the bus.
            frame = bus.recv() => {
                let frame = frame?;
                let now = pacmod.now_us();
                pacmod.lock().handle_frame(&frame, now);
            }
        }
    }
}
