//! Streaming frame decoder for both protocols.
//!
//! Bytes go in with [`Decoder::push`] in whatever chunks the wire delivers; frames come out
//! of [`Decoder::next_event`]. Guarantees: no byte sequence makes it panic or grow without
//! bound; after noise, a bad checksum or a corrupted length it resynchronises on the next
//! header, and every byte that was not part of a good frame is counted in
//! [`DecoderStats::dropped_bytes`].

use std::ops::Range;

use super::packet::{Frame, Protocol};
use super::stuffing::unstuff_into;
use super::{protocol1, protocol2};

/// Result of looking at the start of the buffer (used by the protocol modules).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Scan {
    /// The buffer holds a prefix of a possible frame.
    NeedMore,
    /// The first `n` bytes cannot start a frame.
    Skip(usize),
    /// A frame of `total` bytes whose checksum failed.
    BadChecksum { id: u8, total: usize },
    /// A good frame of `total` bytes; `body` is its (stuffed) code+params range.
    Frame { total: usize, id: u8, body: Range<usize> },
}

/// What the decoder found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeEvent<'a> {
    /// A frame with a good checksum.
    Frame(Frame<'a>),
    /// A frame-shaped run of bytes whose checksum failed; `id` is what its ID byte said
    /// (possibly corrupted itself).
    BadChecksum { id: u8 },
}

/// Counters since the decoder was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    pub frames: u64,
    pub checksum_errors: u64,
    /// Bytes discarded while resynchronising (noise, bad frames, abandoned partial frames).
    pub dropped_bytes: u64,
}

/// The decoder. One per direction of a bus.
pub struct Decoder {
    protocol: Protocol,
    buf: Vec<u8>,
    start: usize,
    /// Unstuffed body of the last P2 frame (P1 frames are returned in place).
    scratch: Vec<u8>,
    stats: DecoderStats,
    drop_bad_frames: bool,
}

/// Bytes buffered beyond any possible frame are noise; keeps memory bounded.
const MAX_BUFFERED: usize = 4 * protocol2::MAX_PACKET_LEN;

impl Decoder {
    pub fn new(protocol: Protocol) -> Decoder {
        Decoder {
            protocol,
            buf: Vec::with_capacity(1024),
            start: 0,
            scratch: Vec::with_capacity(256),
            stats: DecoderStats::default(),
            drop_bad_frames: false,
        }
    }

    /// Servo-firmware behaviour: a frame that fails its checksum is dropped whole instead
    /// of being re-scanned from its second byte (used by the emulator).
    pub fn firmware_mode(mut self) -> Decoder {
        self.drop_bad_frames = true;
        self
    }

    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Bytes received but not yet consumed.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Adds received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && (self.start >= self.buf.len() / 2 || self.buf.len() + bytes.len() > self.buf.capacity()) {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
        if self.pending() > MAX_BUFFERED {
            // Cannot happen with frames of legal length (scan would have resolved them), but
            // keep the bound explicit.
            let excess = self.pending() - MAX_BUFFERED;
            self.drop_bytes(excess);
        }
    }

    /// Drops everything buffered (counted as dropped), e.g. before a new transaction.
    pub fn clear(&mut self) {
        let n = self.pending();
        self.drop_bytes(n);
        self.buf.clear();
        self.start = 0;
    }

    /// Gives up on a partial frame at the head of the buffer (the wire went quiet before it
    /// completed, e.g. its LEN byte was corrupted): skips its first byte so the remaining
    /// bytes are re-scanned by the next [`Decoder::next_event`].
    pub fn abandon_partial(&mut self) {
        if self.pending() > 0 {
            self.drop_bytes(1);
        }
    }

    fn drop_bytes(&mut self, n: usize) {
        self.start += n;
        self.stats.dropped_bytes += n as u64;
    }

    /// The next frame or bad-checksum event, or `None` if more bytes are needed.
    pub fn next_event(&mut self) -> Option<DecodeEvent<'_>> {
        loop {
            let window = &self.buf[self.start..];
            let scan = match self.protocol {
                Protocol::V1 => protocol1::scan(window),
                Protocol::V2 => {
                    if window.is_empty() {
                        Scan::NeedMore
                    } else {
                        protocol2::scan(window)
                    }
                }
            };
            match scan {
                Scan::NeedMore => return None,
                Scan::Skip(n) => self.drop_bytes(n),
                Scan::BadChecksum { id, total } => {
                    self.stats.checksum_errors += 1;
                    // A master re-scans the bad frame's bytes (a real reply may start inside
                    // it); servo firmware drops the whole frame.
                    self.drop_bytes(if self.drop_bad_frames { total } else { 1 });
                    return Some(DecodeEvent::BadChecksum { id });
                }
                Scan::Frame { total, id, body } => {
                    let frame_start = self.start;
                    self.start += total;
                    self.stats.frames += 1;
                    let body = frame_start + body.start..frame_start + body.end;
                    let bytes: &[u8] = match self.protocol {
                        Protocol::V1 => &self.buf[body],
                        Protocol::V2 => {
                            self.scratch.clear();
                            unstuff_into(&self.buf[body], &mut self.scratch);
                            &self.scratch
                        }
                    };
                    // body is never empty: LEN ≥ 2 (P1) / ≥ 3 (P2) guarantees the code byte.
                    let (&code, params) = bytes.split_first()?;
                    return Some(DecodeEvent::Frame(Frame { id, code, params }));
                }
            }
        }
    }
}
