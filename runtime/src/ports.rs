//! Loopback ports for processes started on one host that must bind them later: the fleet
//! launcher's vehicles and their twins, and the tests that start real processes.
//!
//! Asking the kernel for a free port (`bind` to port 0, read it, let go) leaves a window in
//! which any other `bind(0)` on the host — a parallel test's peer, a Zenoh session — can be
//! handed the same port before its intended owner binds it. A port below the kernel's
//! ephemeral range (`/proc/sys/net/ipv4/ip_local_port_range`, 32768 and up by default) is
//! never handed out that way: only someone asking for it by number can take it. Each process
//! walks that span from its own start (seeded by its pid), never hands out a port twice, and
//! checks that the port can be bound right now, for TCP and UDP both.

use std::net::{Ipv4Addr, TcpListener, UdpSocket};
use std::sync::atomic::{AtomicU32, Ordering};

/// The lowest port handed out.
const LOW: u32 = 20_000;
/// The kernel's ephemeral range starts here when its setting cannot be read.
const DEFAULT_EPHEMERAL_LOW: u32 = 32_768;

/// No port in the span is free.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("no free loopback port in {low}..{high} (below the kernel's ephemeral range)")]
pub struct NoFreePort {
    /// The span's first port.
    pub low: u32,
    /// One past its last.
    pub high: u32,
}

/// A loopback port that is free for both TCP and UDP now, below the ephemeral range, and not
/// handed out before by this process.
pub fn free_loopback_port() -> Result<u16, NoFreePort> {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let high = ephemeral_low().clamp(LOW + 1_000, u32::from(u16::MAX));
    let span = high - LOW;
    let start = std::process::id().wrapping_mul(7_919) % span;
    let walk = (0..span).map(|_| (LOW + (start + NEXT.fetch_add(1, Ordering::Relaxed)) % span) as u16);
    first_bindable(walk).ok_or(NoFreePort { low: LOW, high })
}

/// The first of `ports` that TCP and UDP can both bind on loopback now.
fn first_bindable(mut ports: impl Iterator<Item = u16>) -> Option<u16> {
    ports.find(|&p| {
        let addr = (Ipv4Addr::LOCALHOST, p);
        TcpListener::bind(addr).is_ok() && UdpSocket::bind(addr).is_ok()
    })
}

/// The first port of the kernel's ephemeral range.
fn ephemeral_low() -> u32 {
    std::fs::read_to_string("/proc/sys/net/ipv4/ip_local_port_range")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(DEFAULT_EPHEMERAL_LOW)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ports_are_distinct_bindable_and_below_the_ephemeral_range() {
        let ports: Vec<u16> = (0..50).map(|_| free_loopback_port().unwrap()).collect();
        let mut sorted = ports.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), ports.len(), "handed out twice: {ports:?}");
        for p in ports {
            assert!(u32::from(p) >= LOW && u32::from(p) < ephemeral_low(), "{p}");
            let l = TcpListener::bind((Ipv4Addr::LOCALHOST, p)).unwrap();
            assert_eq!(l.local_addr().unwrap().port(), p);
        }
    }

    #[test]
    fn a_port_in_use_for_either_protocol_is_skipped() {
        let udp = UdpSocket::bind((Ipv4Addr::LOCALHOST, 0)).unwrap();
        let tcp = TcpListener::bind((Ipv4Addr::LOCALHOST, 0)).unwrap();
        let (u, t) = (udp.local_addr().unwrap().port(), tcp.local_addr().unwrap().port());
        let free = free_loopback_port().unwrap();
        assert_eq!(first_bindable([u, t, free].into_iter()), Some(free));
        assert_eq!(first_bindable([u, t].into_iter()), None);
    }
}
