//! Ports on loopback for the processes `tether run` (and a test) starts and tells each other
//! about before any of them listens.
//!
//! A port the kernel hands out for port 0 and that is then released is not safe to pass on: it
//! lies in the ephemeral range, from which the kernel also picks the local port of every
//! outgoing connection, and a CI run saw one taken by the next connection of a running mission
//! before the process it was meant for could bind it ("Address already in use"). Ports below
//! that range are never handed out for connections, so one found free here stays free unless
//! another program listens on it in between.

use std::net::{Ipv4Addr, TcpListener, UdpSocket};
use std::sync::atomic::{AtomicU32, Ordering};

/// The lowest port handed out: above the well-known and most registered service ports.
const LOWEST: u32 = 10_000;

/// Linux's default first ephemeral port, used when the system's range cannot be read.
const DEFAULT_EPHEMERAL_LOW: u32 = 32_768;

/// Calls so far in this process: each call starts its search one port further on, so one
/// process never hands out a port twice while the first taker has not yet bound it.
static CALLS: AtomicU32 = AtomicU32::new(0);

/// A loopback port free for both TCP and UDP (QUIC listens on UDP) below the ephemeral range.
/// Processes search from different places (their pid), so two runs on one machine rarely try
/// the same ports.
pub fn free_port() -> std::io::Result<u16> {
    // A system whose ephemeral range leaves no room below it: any port may collide, search all.
    let high = match ephemeral_low() {
        low if low > LOWEST + 1_000 => low.min(u32::from(u16::MAX) + 1),
        _ => u32::from(u16::MAX) + 1,
    };
    let span = high - LOWEST;
    let from = std::process::id().wrapping_mul(7919) % span;
    let first = CALLS.fetch_add(1, Ordering::Relaxed);
    for i in 0..span {
        let port = (LOWEST + (from + first + i) % span) as u16;
        if is_free(port) {
            // The next call starts past this one.
            CALLS.fetch_add(i, Ordering::Relaxed);
            return Ok(port);
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AddrInUse,
        format!("no loopback port from {LOWEST} to {high} is free"),
    ))
}

fn is_free(port: u16) -> bool {
    let tcp = TcpListener::bind((Ipv4Addr::LOCALHOST, port));
    let udp = UdpSocket::bind((Ipv4Addr::LOCALHOST, port));
    tcp.is_ok() && udp.is_ok()
}

/// The first port of the system's ephemeral range.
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
    fn ports_are_free_below_the_ephemeral_range_and_never_repeat() {
        let ports: Vec<u16> = (0..20).map(|_| free_port().unwrap()).collect();
        for &p in &ports {
            assert!(u32::from(p) >= LOWEST, "{p}");
            if ephemeral_low() > LOWEST + 1_000 {
                assert!(u32::from(p) < ephemeral_low(), "{p}");
            }
        }
        let mut unique = ports.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), ports.len(), "{ports:?}");
        // A port taken is skipped.
        let held = TcpListener::bind((Ipv4Addr::LOCALHOST, free_port().unwrap())).unwrap();
        let taken = held.local_addr().unwrap().port();
        assert!((0..20).all(|_| free_port().unwrap() != taken));
    }
}
