//! Helpers of the zenoh tests: sessions on 127.0.0.1, each test on its own port.
#![allow(dead_code)]

use appeal_zenoh::SessionOptions;
use std::time::{Duration, Instant};
use zenoh::Session;

/// A free TCP port on 127.0.0.1 (bound, then released for zenoh to bind).
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port")
}

pub fn endpoint(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// A peer that listens on `port`.
pub fn listener(port: u16) -> Session {
    SessionOptions::listen_on(&endpoint(port))
        .open()
        .expect("listen on loopback")
}

/// A peer that connects to `port`.
pub fn connector(port: u16) -> Session {
    SessionOptions::connect_to(&endpoint(port))
        .open()
        .expect("connect on loopback")
}

/// Waits (bounded) until `cond` holds.
pub fn eventually(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + limit;
    while Instant::now() < end {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    cond()
}
