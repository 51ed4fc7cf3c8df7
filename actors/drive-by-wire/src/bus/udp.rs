//! PACMOD's CAN bus through a cannelloni tunnel: CAN frames in UDP datagrams
//! ([`super::cannelloni`] format) between a local address and the tunnel's far end — a
//! `cannelloni` gateway on a real CAN bus, or the simulated PACMOD of another process
//! ([`crate::sim_pacmod::PacmodTwin`]).
//!
//! [`UdpCanBus`] is the actor's async bus, [`BlockingUdpCan`] the brake hold's. Neither
//! socket is `connect`ed: frames go out with `send_to`, so an ICMP port-unreachable from an
//! absent peer never surfaces as an error on a later call, and a peer that restarts on the
//! same address is heard again at once. Datagrams from any address but the peer's are
//! ignored; a malformed datagram is counted, logged (at most once a second) and skipped,
//! never an error. Each frame sent is one datagram with the next sequence number.

use std::collections::VecDeque;
use std::io;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use super::cannelloni::{self, CannelloniError};
use super::{BusError, CanBus};
use crate::codec::PacmodFrame;
use crate::config::CanOverUdp;

/// Large enough for any UDP datagram (a cannelloni gateway may send more than one MTU).
const RECV_BUFFER_LEN: usize = 65_536;
/// Least time between two warnings about malformed datagrams.
const WARN_EVERY: Duration = Duration::from_secs(1);
/// Frames [`BlockingUdpCan::drain`] returns per call at most.
const DRAIN_MAX_FRAMES: usize = 256;

/// The interface name of a tunnel, for logs: `udp:<bind>-><peer>`.
fn iface_name(bind: SocketAddr, peer: SocketAddr) -> String {
    format!("udp:{bind}->{peer}")
}

/// The configured ends, parsed (a bad address is an `InvalidInput` I/O error naming the key).
fn endpoints(cfg: &CanOverUdp) -> Result<(SocketAddr, SocketAddr), BusError> {
    let bad = |key: &str, e: std::net::AddrParseError| BusError::Io {
        iface: format!("udp:{}->{}", cfg.bind, cfg.peer),
        source: io::Error::new(io::ErrorKind::InvalidInput, format!("can_over_udp.{key}: {e}")),
    };
    Ok((cfg.bind_addr().map_err(|e| bad("bind", e))?, cfg.peer_addr().map_err(|e| bad("peer", e))?))
}

/// Bind a std socket, non-blocking.
fn bind_std(bind: SocketAddr, peer: SocketAddr) -> Result<std::net::UdpSocket, BusError> {
    let io = |source| BusError::Io { iface: iface_name(bind, peer), source };
    let socket = std::net::UdpSocket::bind(bind).map_err(io)?;
    socket.set_nonblocking(true).map_err(io)?;
    Ok(socket)
}

/// A caller's bound socket made non-blocking: its address and the bus's name in errors.
fn adopt(socket: &std::net::UdpSocket, peer: SocketAddr) -> Result<(SocketAddr, String), BusError> {
    let named = |iface: String| move |source| BusError::Io { iface, source };
    let local = socket.local_addr().map_err(named(format!("udp:?->{peer}")))?;
    let iface = iface_name(local, peer);
    socket.set_nonblocking(true).map_err(named(iface.clone()))?;
    Ok((local, iface))
}

/// The receiving half shared by both buses and the simulated PACMOD's twin: keeps the
/// peer's frames not yet taken, counts and rate-limits malformed datagrams.
#[derive(Debug)]
pub(crate) struct Inbound {
    iface: String,
    peer: SocketAddr,
    queue: VecDeque<PacmodFrame>,
    buf: Box<[u8]>,
    malformed: u64,
    last_warn: Option<Instant>,
}

impl Inbound {
    pub(crate) fn new(iface: String, peer: SocketAddr) -> Self {
        Self {
            iface,
            peer,
            queue: VecDeque::new(),
            buf: vec![0; RECV_BUFFER_LEN].into_boxed_slice(),
            malformed: 0,
            last_warn: None,
        }
    }

    /// The buffer to receive the next datagram into.
    pub(crate) fn buf(&mut self) -> &mut [u8] {
        &mut self.buf
    }

    /// Take the `len` bytes received into [`Inbound::buf`] from `from`.
    pub(crate) fn take(&mut self, len: usize, from: SocketAddr) {
        if from != self.peer {
            tracing::debug!(iface = %self.iface, %from, "datagram from another address than the peer: ignored");
            return;
        }
        match cannelloni::decode(&self.buf[..len.min(self.buf.len())]) {
            Ok(d) => self.queue.extend(d.frames),
            Err(e) => self.malformed(e),
        }
    }

    fn malformed(&mut self, error: CannelloniError) {
        self.malformed += 1;
        if self.last_warn.is_none_or(|t| t.elapsed() >= WARN_EVERY) {
            self.last_warn = Some(Instant::now());
            tracing::warn!(iface = %self.iface, %error, malformed = self.malformed, "malformed cannelloni datagram skipped");
        }
    }

    pub(crate) fn pop(&mut self) -> Option<PacmodFrame> {
        self.queue.pop_front()
    }

    pub(crate) fn malformed_count(&self) -> u64 {
        self.malformed
    }

    pub(crate) fn iface(&self) -> &str {
        &self.iface
    }

    pub(crate) fn peer(&self) -> SocketAddr {
        self.peer
    }

    /// A receive error that an unconnected socket may still report for an earlier send (an
    /// ICMP error on some systems): not the socket's failure.
    pub(crate) fn is_transient(e: &io::Error) -> bool {
        matches!(
            e.kind(),
            io::ErrorKind::ConnectionRefused | io::ErrorKind::ConnectionReset | io::ErrorKind::Interrupted
        )
    }
}

/// The sending half: the sequence number and a reusable datagram buffer.
#[derive(Debug, Default)]
pub(crate) struct Outbound {
    seq: u8,
    buf: Vec<u8>,
}

impl Outbound {
    /// The next datagram, holding the first frames of `frames`; returns it and how many
    /// frames it holds.
    pub(crate) fn datagram(&mut self, frames: &[PacmodFrame]) -> (&[u8], usize) {
        let n = cannelloni::encode(self.seq, frames, &mut self.buf);
        self.seq = self.seq.wrapping_add(1);
        (&self.buf, n)
    }
}

/// PACMOD's bus through a cannelloni tunnel, on tokio.
#[derive(Debug)]
pub struct UdpCanBus {
    socket: tokio::net::UdpSocket,
    local: SocketAddr,
    inbound: Inbound,
    outbound: Outbound,
}

impl UdpCanBus {
    /// Bind `bind` (e.g. `0.0.0.0:20000`; port 0 picks a free one, see
    /// [`UdpCanBus::local_addr`]) and talk to the tunnel's far end at `peer`. Call within a
    /// tokio runtime.
    pub fn open(bind: SocketAddr, peer: SocketAddr) -> Result<Self, BusError> {
        Self::from_std(bind_std(bind, peer)?, peer)
    }

    /// [`UdpCanBus::open`] on the configured ends. Call within a tokio runtime.
    pub fn from_config(cfg: &CanOverUdp) -> Result<Self, BusError> {
        let (bind, peer) = endpoints(cfg)?;
        Self::open(bind, peer)
    }

    /// Use an already-bound socket (a caller binds first to learn its port) with `peer` as
    /// the far end. Call within a tokio runtime.
    pub fn from_std(socket: std::net::UdpSocket, peer: SocketAddr) -> Result<Self, BusError> {
        let (local, iface) = adopt(&socket, peer)?;
        if tokio::runtime::Handle::try_current().is_err() {
            return Err(BusError::Io { iface, source: io::Error::other("UdpCanBus needs a tokio runtime") });
        }
        let socket =
            tokio::net::UdpSocket::from_std(socket).map_err(|source| BusError::Io { iface: iface.clone(), source })?;
        Ok(Self { socket, local, inbound: Inbound::new(iface, peer), outbound: Outbound::default() })
    }

    /// The address bound (with the port picked when bound to port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The tunnel's far end.
    pub fn peer(&self) -> SocketAddr {
        self.inbound.peer()
    }

    /// Malformed datagrams from the peer skipped since opening.
    pub fn malformed(&self) -> u64 {
        self.inbound.malformed_count()
    }

    /// Send `frames` to the peer, as many to a datagram as fit (one datagram for a period's
    /// reports), as a `cannelloni` gateway batches what it read from its bus.
    pub async fn send_all(&mut self, frames: &[PacmodFrame]) -> Result<(), BusError> {
        let peer = self.inbound.peer();
        let mut rest = frames;
        while !rest.is_empty() {
            let (datagram, n) = self.outbound.datagram(rest);
            if let Err(source) = self.socket.send_to(datagram, peer).await {
                return Err(BusError::Io { iface: self.inbound.iface().to_owned(), source });
            }
            rest = &rest[n..];
        }
        Ok(())
    }
}

impl CanBus for UdpCanBus {
    type Frame = PacmodFrame;

    fn interface(&self) -> &str {
        self.inbound.iface()
    }

    async fn send(&mut self, frame: &PacmodFrame) -> Result<(), BusError> {
        let peer = self.inbound.peer();
        let (datagram, _) = self.outbound.datagram(std::slice::from_ref(frame));
        match self.socket.send_to(datagram, peer).await {
            Ok(_) => Ok(()),
            Err(source) => Err(BusError::Io { iface: self.inbound.iface().to_owned(), source }),
        }
    }

    async fn recv(&mut self) -> Result<PacmodFrame, BusError> {
        // Cancel-safe: `recv_from` is, and frames of a datagram wait in the queue.
        loop {
            if let Some(f) = self.inbound.pop() {
                return Ok(f);
            }
            match self.socket.recv_from(self.inbound.buf()).await {
                Ok((len, from)) => self.inbound.take(len, from),
                Err(e) if Inbound::is_transient(&e) => {}
                Err(source) => return Err(BusError::Io { iface: self.inbound.iface().to_owned(), source }),
            }
        }
    }
}

/// The brake hold's bus through a cannelloni tunnel: a non-blocking std socket, for a plain
/// thread (see [`crate::safe_state::BlockingBus`]).
#[derive(Debug)]
pub struct BlockingUdpCan {
    socket: std::net::UdpSocket,
    local: SocketAddr,
    inbound: Inbound,
    outbound: Outbound,
}

impl BlockingUdpCan {
    /// Bind `bind` non-blocking and talk to the tunnel's far end at `peer`.
    pub fn open(bind: SocketAddr, peer: SocketAddr) -> Result<Self, BusError> {
        Self::from_std(bind_std(bind, peer)?, peer)
    }

    /// [`BlockingUdpCan::open`] on the configured ends.
    pub fn from_config(cfg: &CanOverUdp) -> Result<Self, BusError> {
        let (bind, peer) = endpoints(cfg)?;
        Self::open(bind, peer)
    }

    /// Use an already-bound socket (made non-blocking here) with `peer` as the far end.
    pub fn from_std(socket: std::net::UdpSocket, peer: SocketAddr) -> Result<Self, BusError> {
        let (local, iface) = adopt(&socket, peer)?;
        Ok(Self { socket, local, inbound: Inbound::new(iface, peer), outbound: Outbound::default() })
    }

    /// The address bound.
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// Malformed datagrams from the peer skipped since opening.
    pub fn malformed(&self) -> u64 {
        self.inbound.malformed_count()
    }
}

impl crate::safe_state::BlockingBus for BlockingUdpCan {
    fn drain(&mut self, _now_us: u64) -> Vec<PacmodFrame> {
        let mut out = Vec::new();
        // Bounded (frames and datagrams): a flooded tunnel must not starve the brake frames.
        // Frames beyond the bound wait for the next call.
        for _ in 0..DRAIN_MAX_FRAMES {
            while out.len() < DRAIN_MAX_FRAMES {
                match self.inbound.pop() {
                    Some(f) => out.push(f),
                    None => break,
                }
            }
            if out.len() >= DRAIN_MAX_FRAMES {
                break;
            }
            match self.socket.recv_from(self.inbound.buf()) {
                Ok((len, from)) => self.inbound.take(len, from),
                Err(e) if Inbound::is_transient(&e) => {}
                Err(_) => break,
            }
        }
        out
    }

    fn send(&mut self, frame: &PacmodFrame, _now_us: u64) -> Result<(), BusError> {
        let peer = self.inbound.peer();
        let (datagram, _) = self.outbound.datagram(std::slice::from_ref(frame));
        match self.socket.send_to(datagram, peer) {
            Ok(_) => Ok(()),
            Err(source) => Err(BusError::Io { iface: self.inbound.iface().to_owned(), source }),
        }
    }
}
