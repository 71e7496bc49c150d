//! [`EmulatedLink`]: a [`Transport`] with an emulated chain at the other end, at logical time.
//!
//! This is the deterministic, non-sleeping mode the simulator uses: no threads, no wall
//! clock. Every byte is charged its wire time at the chain's baud (10 bits per byte), each
//! reply starts after the servo's Return Delay Time, and `receive` advances logical time to
//! when the bytes it returns have arrived (or to the deadline when nothing arrives).
//! Guarantees: the same traffic gives the same bytes at the same logical times, always.

use std::collections::VecDeque;
use std::time::Duration;

use crate::dxl::transport::{Transport, TransportError, wire_nanos};

use super::chain::{Chain, ChainConfig};

/// Byte counters of an emulated link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Bytes the master sent.
    pub sent: u64,
    /// Bytes the servos put on the wire.
    pub replied: u64,
}

/// The master's end of a wire with an emulated chain on it.
pub struct EmulatedLink {
    chain: Chain,
    now_ns: u64,
    wire_free_ns: u64,
    /// Reply bytes in flight with their arrival times (ascending).
    inbound: VecDeque<(u64, u8)>,
    stats: LinkStats,
}

impl EmulatedLink {
    /// A link to a new chain built from `config`.
    pub fn new(config: &ChainConfig) -> Result<EmulatedLink, String> {
        Ok(EmulatedLink::with_chain(Chain::new(config)?))
    }

    /// A link to an existing chain (its logical time continues).
    pub fn with_chain(chain: Chain) -> EmulatedLink {
        let now_ns = chain.time_ns();
        EmulatedLink { chain, now_ns, wire_free_ns: now_ns, inbound: VecDeque::new(), stats: LinkStats::default() }
    }

    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    pub fn chain_mut(&mut self) -> &mut Chain {
        &mut self.chain
    }

    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Logical time in nanoseconds.
    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }
}

impl Transport for EmulatedLink {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let baud = self.chain.baud();
        let start = self.now_ns.max(self.wire_free_ns);
        let end = start + wire_nanos(bytes.len(), baud);
        self.now_ns = end;
        self.wire_free_ns = end;
        self.stats.sent += bytes.len() as u64;
        let byte_ns = wire_nanos(1, baud);
        for reply in self.chain.receive(bytes, end) {
            for (k, &b) in reply.bytes.iter().enumerate() {
                self.inbound.push_back((reply.start_ns + (k as u64 + 1) * byte_ns, b));
            }
            self.wire_free_ns = self.wire_free_ns.max(reply.start_ns + reply.bytes.len() as u64 * byte_ns);
            self.stats.replied += reply.bytes.len() as u64;
        }
        Ok(())
    }

    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let deadline = self.now_ns.saturating_add(u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX));
        let mut n = 0;
        while n < buf.len() {
            match self.inbound.front() {
                Some(&(arrival, byte)) if arrival <= deadline => {
                    buf[n] = byte;
                    n += 1;
                    self.now_ns = self.now_ns.max(arrival);
                    self.inbound.pop_front();
                }
                _ => break,
            }
        }
        if n == 0 {
            self.now_ns = deadline;
        }
        Ok(n)
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        while self.inbound.front().is_some_and(|&(arrival, _)| arrival <= self.now_ns) {
            self.inbound.pop_front();
        }
        Ok(())
    }

    fn baud(&self) -> u32 {
        self.chain.baud()
    }

    fn now(&self) -> Duration {
        Duration::from_nanos(self.now_ns)
    }

    fn wait_until(&mut self, t: Duration) {
        let t = u64::try_from(t.as_nanos()).unwrap_or(u64::MAX);
        self.now_ns = self.now_ns.max(t);
        self.chain.advance_to(self.now_ns);
    }

    fn send_at(&mut self, bytes: &[u8], at: Duration) -> Result<(), TransportError> {
        // Logical time: waiting is advancing the clock.
        self.wait_until(at);
        self.send(bytes)
    }

    fn describe(&self) -> String {
        format!("emulated Protocol {} chain of {} servos", self.chain.protocol(), self.chain.servos().len())
    }
}
