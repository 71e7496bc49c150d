//! A non-blocking UDP endpoint with bounded work per call: [`Endpoint::drain`] reads at most
//! `cap` datagrams and returns, whatever is still queued, so a robot's control loop can poll it
//! once per tick and a flood of junk costs it at most `cap` reads (the kernel drops what
//! overflows its receive buffer).
//!
//! Guarantees: never blocks (the socket is non-blocking); never allocates after `bind`; a
//! datagram larger than [`MAX_DATAGRAM`] is reported with its length capped at
//! `MAX_DATAGRAM + 1` (the receiver's "oversized"), never read into a growing buffer; errors of
//! single reads (e.g. an ICMP port-unreachable reported by Linux) are counted and the call goes
//! on, bounded by `cap`.

use std::io;
use std::net::{SocketAddr, UdpSocket};

use crate::team::MAX_DATAGRAM;

/// The most bytes kept of one datagram: one more than the limit, to see that it was larger.
const BUFFER: usize = 2048;

/// What one [`Endpoint::drain`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Drained {
    /// Datagrams handed to the handler.
    pub datagrams: usize,
    /// Reads that failed (other than "nothing queued").
    pub errors: usize,
    /// The call stopped at `cap` (more may be queued).
    pub capped: bool,
}

/// A bound, non-blocking, broadcast-enabled UDP socket and its receive buffer.
pub struct Endpoint {
    socket: UdpSocket,
    buffer: Box<[u8; BUFFER]>,
}

impl Endpoint {
    /// Binds `addr` (port 0: an ephemeral port), non-blocking, broadcast allowed.
    pub fn bind(addr: SocketAddr) -> io::Result<Endpoint> {
        let socket = UdpSocket::bind(addr)?;
        socket.set_nonblocking(true)?;
        socket.set_broadcast(true)?;
        Ok(Endpoint { socket, buffer: Box::new([0; BUFFER]) })
    }

    /// The bound address (with the ephemeral port the system chose).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Sends one datagram (non-blocking: a full send buffer is an error, not a wait).
    pub fn send_to(&self, bytes: &[u8], to: SocketAddr) -> io::Result<usize> {
        self.socket.send_to(bytes, to)
    }

    /// Reads at most `cap` queued datagrams, each handed to `handle` with its sender.
    pub fn drain(&mut self, cap: usize, mut handle: impl FnMut(&[u8], SocketAddr)) -> Drained {
        let mut done = Drained::default();
        while done.datagrams + done.errors < cap {
            match self.socket.recv_from(&mut self.buffer[..]) {
                Ok((len, from)) => {
                    // A datagram longer than the buffer is cut by the kernel: report it as just
                    // over the limit, which every decoder here rejects as oversized.
                    let len = if len >= BUFFER { MAX_DATAGRAM + 1 } else { len };
                    handle(&self.buffer[..len], from);
                    done.datagrams += 1;
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => return done,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(_) => done.errors += 1,
            }
        }
        done.capped = true;
        done
    }
}
