//! The byte pipe under the protocol: the [`Transport`] trait and two implementations, the
//! [`SerialTransport`] over a real port or pty (`serialport`, default features off) and the
//! thread-safe in-memory [`memory_pair`] (in [`super::memory_port`]). The deterministic,
//! logical-time transport with an emulator inside is [`crate::dxl::emulator::EmulatedLink`].
//!
//! Guarantees: `receive` never blocks longer than its timeout (the caller owns the
//! per-packet deadline; serialport's own timeout restarts per chunk); `send` on a port made
//! with [`SerialTransport::never_wait_to_write`] never waits: bytes the other end has no room
//! for are [`TransportError::Full`], not a hang (on other ports a write that finds no room
//! within the latest receive timeout is `Full` too); `wait_until` on wall clocks ends within
//! a few µs of its target (it spins the last stretch, see [`pace_until_ns`]); every error
//! says which port, what failed and what to check.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::fmt;
use std::io::{self, Read, Write};
use std::os::fd::AsRawFd;
use std::path::Path;
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};

pub use super::memory_port::{HandOverStats, LatencyHistogram, MemoryPort, memory_pair};

/// A half-duplex byte pipe with a clock.
///
/// The clock is wall time for real ports and logical time for emulated links, so the bus
/// master measures cycles and deadlines the same way in both.
pub trait Transport {
    /// Transmits all of `bytes`. May return before they have left the wire (USB adapters,
    /// ptys); callers that wait for replies add the transmit time themselves. A peer that
    /// does not read (its buffer is full) gives [`TransportError::Full`].
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Reads at most `buf.len()` bytes, waiting at most `timeout` for the first; `Ok(0)`
    /// means nothing arrived in time.
    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;
    /// Drops bytes received and not yet read (the SDK does this before every transmit).
    fn discard_input(&mut self) -> Result<(), TransportError>;
    /// Line rate in bit/s (8N1: 10 bits per byte).
    fn baud(&self) -> u32;
    /// Time since the transport was made.
    fn now(&self) -> Duration;
    /// Waits until `now() >= t` (sleeps, then spins, on real ports; advances logical time on
    /// emulated ones).
    fn wait_until(&mut self, t: Duration);
    /// Transmits `bytes` so that they arrive at `at` on this transport's clock, not earlier
    /// (an emulator handing over a reply when its last byte would have arrived). Transports
    /// that can schedule delivery (the in-memory pair) return at once; the default waits
    /// until `at`, then sends.
    ///
    /// The default is for wall clocks (a transport whose clock only moves when told, like
    /// logical time, must override it): it sleeps, then spins the last [`SEND_AT_SPIN_NS`],
    /// longer than `wait_until`, because a reply must not be late and the thread handing it
    /// over (an emulator's) has nothing else to do meanwhile, while a sleep on a loaded
    /// machine can end milliseconds late.
    fn send_at(&mut self, bytes: &[u8], at: Duration) -> Result<(), TransportError> {
        pace_until_ns_within(|| duration_ns(self.now()), duration_ns(at), SEND_AT_SPIN_NS);
        self.send(bytes)
    }
    /// When the peer wrote the last byte that the latest `receive` returned, on this
    /// transport's clock, if the transport can know (the in-memory pair can; a serial port
    /// or a pty cannot, so the default is `None`).
    fn peer_write_time(&self) -> Option<Duration> {
        None
    }
    /// What this transport is, for messages (e.g. the port path).
    fn describe(&self) -> String;
}

/// Time to transfer `bytes` at `baud` with 10 bits per byte.
pub fn wire_time(bytes: usize, baud: u32) -> Duration {
    Duration::from_nanos(wire_nanos(bytes, baud))
}

/// [`wire_time`] in nanoseconds.
pub fn wire_nanos(bytes: usize, baud: u32) -> u64 {
    (bytes as u64 * 10 * 1_000_000_000) / u64::from(baud.max(1))
}

/// `d` in nanoseconds, saturating.
pub(crate) fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// Stretches shorter than this before a target time are spun rather than slept: a sleep
/// ends late by the thread's wake-up latency (with [`precise_timers`]: ~10–20 µs on an idle
/// machine, more under load; with Linux's default 50 µs timer slack: 50–100 µs, several bytes
/// at 1 Mbaud, where a U2D2 has no scheduler in the loop).
pub(crate) const PACE_SPIN_NS: u64 = 100_000;
/// A spin that goes on longer than this yields this often, so that it cannot starve the
/// other end on a 2-core machine. Not shorter, because with another runnable task on the
/// core a yield can give it away for a whole time slice (milliseconds): the usual spins (the
/// last 100 µs of a wait, a READ's 220 µs turn-around on the emulator side) never yield.
pub const PACE_YIELD_EVERY_NS: u64 = 500_000;

thread_local! {
    static PRECISE_TIMERS: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Sets the calling thread's timer slack to 1 ns (once per thread), so its timed sleeps and
/// condition-variable waits end when asked rather than up to 50 µs later (Linux's default
/// slack). Costs nothing but slightly more precise timer interrupts for this thread.
pub(crate) fn precise_timers() {
    PRECISE_TIMERS.with(|done| {
        if !done.get() {
            done.set(true);
            // SAFETY: PR_SET_TIMERSLACK takes one integer argument and only changes the
            // calling thread's timer slack.
            unsafe {
                libc::prctl(
                    libc::PR_SET_TIMERSLACK,
                    1 as libc::c_ulong,
                    0 as libc::c_ulong,
                    0 as libc::c_ulong,
                    0 as libc::c_ulong,
                );
            }
        }
    });
}

/// How long before its due time [`Transport::send_at`]'s default stops sleeping and spins.
pub const SEND_AT_SPIN_NS: u64 = 1_500_000;

/// Waits until `now() >= t_ns`: sleeps (with [`precise_timers`]) while more than
/// [`PACE_SPIN_NS`] away, then spins with `spin_loop`.
pub fn pace_until_ns(now: impl Fn() -> u64, t_ns: u64) {
    pace_until_ns_within(now, t_ns, PACE_SPIN_NS);
}

/// Like [`pace_until_ns`] with a spin window of `spin_ns`; a spin longer than
/// [`PACE_YIELD_EVERY_NS`] yields that often.
pub fn pace_until_ns_within(now: impl Fn() -> u64, t_ns: u64, spin_ns: u64) {
    let mut spun_since_yield = None;
    loop {
        let current = now();
        if current >= t_ns {
            return;
        }
        let left = t_ns - current;
        if left > spin_ns {
            precise_timers();
            std::thread::sleep(Duration::from_nanos(left - spin_ns));
            continue;
        }
        let since = *spun_since_yield.get_or_insert(current);
        if current - since >= PACE_YIELD_EVERY_NS {
            std::thread::yield_now();
            spun_since_yield = None;
        } else {
            for _ in 0..16 {
                std::hint::spin_loop();
            }
        }
    }
}

/// What went wrong with a port.
#[derive(Debug)]
pub enum TransportError {
    /// The path does not exist.
    NotFound { port: String },
    /// Another program holds the port.
    Busy { port: String },
    /// No permission to open the port.
    PermissionDenied { port: String },
    /// Any other failure to open or use the port.
    Io { port: String, action: &'static str, source: io::Error },
    /// The other end went away (pty closed, USB adapter unplugged, memory peer dropped).
    Disconnected { port: String },
    /// The other end is not reading and its buffer is full: the last `unsent` bytes of a
    /// send did not go out.
    Full { port: String, unsent: usize },
}

impl fmt::Display for TransportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TransportError::NotFound { port } => write!(
                f,
                "serial port `{port}` does not exist: check that the USB2Dynamixel/U2D2 is plugged in \
                 and look for it with `ls /dev/ttyUSB* /dev/ttyACM*`"
            ),
            TransportError::Busy { port } => write!(
                f,
                "serial port `{port}` is busy: another program (Dynamixel Wizard, another nbh, a \
                 terminal) has it open; close that program and try again"
            ),
            TransportError::PermissionDenied { port } => write!(
                f,
                "no permission to open `{port}`: add yourself to the port's group (usually \
                 `sudo usermod -aG dialout $USER`, then log in again)"
            ),
            TransportError::Io { port, action, source } => write!(f, "serial port `{port}`: {action} failed: {source}"),
            TransportError::Disconnected { port } => {
                write!(f, "serial port `{port}` was disconnected: check the cable and the adapter")
            }
            TransportError::Full { port, unsent } => write!(
                f,
                "serial port `{port}`: {unsent} bytes could not be sent because the other end is not reading \
                 (its buffer is full): check that the program on the other end is still running"
            ),
        }
    }
}

impl std::error::Error for TransportError {}

/// A real serial port (USB2Dynamixel, U2D2, RS-485 adapter) or a pty, via `serialport`.
pub struct SerialTransport {
    port: TTYPort,
    name: String,
    baud: u32,
    timeout: Duration,
    epoch: Instant,
    /// Writes take what the port has room for now and never wait ([`Self::never_wait_to_write`]).
    never_wait_to_write: bool,
}

impl SerialTransport {
    /// Opens `path` at `baud`, exclusively (a second user gets [`TransportError::Busy`]).
    pub fn open(path: &str, baud: u32) -> Result<SerialTransport, TransportError> {
        let port_name = path.to_string();
        if !Path::new(path).exists() {
            return Err(TransportError::NotFound { port: port_name });
        }
        let port = serialport::new(path, baud).timeout(Duration::from_millis(1)).open_native().map_err(|e| {
            let text = e.to_string();
            // serialport reports a held lock as NoDevice; look at the text first.
            if text.contains("exclusive") || text.contains("busy") || text.contains("Resource") {
                return TransportError::Busy { port: port_name.clone() };
            }
            match e.kind() {
                serialport::ErrorKind::NoDevice => TransportError::NotFound { port: port_name.clone() },
                serialport::ErrorKind::Io(io::ErrorKind::PermissionDenied) => {
                    TransportError::PermissionDenied { port: port_name.clone() }
                }
                _ => TransportError::Io { port: port_name.clone(), action: "open", source: io::Error::other(text) },
            }
        })?;
        Ok(SerialTransport::from_port(port, path.to_string(), baud))
    }

    /// Wraps an already open port (e.g. the master side of a `TTYPort::pair()`).
    pub fn from_port(port: TTYPort, name: String, baud: u32) -> SerialTransport {
        SerialTransport {
            port,
            name,
            baud,
            timeout: Duration::from_millis(1),
            epoch: Instant::now(),
            never_wait_to_write: false,
        }
    }

    /// Makes writes never wait: what the other end has no room for is not sent, and `send`
    /// says so with [`TransportError::Full`]. For an emulator's end of a pty: a servo's bytes go
    /// out on the wire whether anyone listens or not, and a client that stopped reading must
    /// neither stall the emulator nor end it. (Otherwise a write waits for room as long as
    /// the latest receive timeout, and a blocking write of more than the room left would
    /// wait until the client reads.)
    pub fn never_wait_to_write(mut self) -> Result<SerialTransport, TransportError> {
        let fd = self.port.as_raw_fd();
        // SAFETY: F_GETFL/F_SETFL on the port's own open descriptor only change its flags.
        let ok = unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            flags >= 0 && libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) >= 0
        };
        if !ok {
            return Err(self.io("switch to non-blocking writes", io::Error::last_os_error()));
        }
        self.never_wait_to_write = true;
        Ok(self)
    }

    /// One write: through `serialport` (waits up to the timeout for room), or straight to
    /// the non-blocking descriptor (no wait at all).
    fn write_once(&mut self, bytes: &[u8]) -> io::Result<usize> {
        if !self.never_wait_to_write {
            return self.port.write(bytes);
        }
        // SAFETY: writes at most `bytes.len()` bytes from a valid slice to the port's open
        // descriptor.
        let n = unsafe { libc::write(self.port.as_raw_fd(), bytes.as_ptr().cast(), bytes.len()) };
        usize::try_from(n).map_err(|_| io::Error::last_os_error())
    }

    fn io(&self, action: &'static str, source: io::Error) -> TransportError {
        match source.kind() {
            io::ErrorKind::BrokenPipe | io::ErrorKind::UnexpectedEof => {
                TransportError::Disconnected { port: self.name.clone() }
            }
            // EIO is what Linux gives for a vanished USB adapter or a pty whose other side closed.
            _ if source.raw_os_error() == Some(libc::EIO) => TransportError::Disconnected { port: self.name.clone() },
            _ => TransportError::Io { port: self.name.clone(), action, source },
        }
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let mut written = 0;
        while written < bytes.len() {
            match self.write_once(&bytes[written..]) {
                Ok(0) => return Err(self.io("write", io::ErrorKind::WriteZero.into())),
                Ok(n) => written += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock => {
                    return Err(TransportError::Full { port: self.name.clone(), unsent: bytes.len() - written });
                }
                Err(e) => return Err(self.io("write", e)),
            }
        }
        // No tcdrain: on USB adapters it costs a USB round trip per packet, and the callers
        // book transmit time themselves (see `Client`), as the ROBOTIS SDK does. The adapter
        // (U2D2, USB2Dynamixel) switches the RS-485 direction in hardware.
        Ok(())
    }

    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        if buf.is_empty() {
            return Ok(0);
        }
        self.receive_once(buf, timeout)
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        self.port
            .clear(serialport::ClearBuffer::Input)
            .map_err(|e| self.io("clear input", io::Error::other(e.to_string())))
    }

    fn baud(&self) -> u32 {
        self.baud
    }

    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn wait_until(&mut self, t: Duration) {
        let epoch = self.epoch;
        pace_until_ns(|| u64::try_from(epoch.elapsed().as_nanos()).unwrap_or(u64::MAX), duration_ns(t));
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

impl SerialTransport {
    fn receive_once(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        precise_timers();
        if timeout != self.timeout {
            self.port.set_timeout(timeout).map_err(|e| self.io("set timeout", io::Error::other(e.to_string())))?;
            self.timeout = timeout;
        }
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock => Ok(0),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(0),
            Err(e) => Err(self.io("read", e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_time_is_ten_bits_per_byte() {
        assert_eq!(wire_time(100, 1_000_000), Duration::from_micros(1000));
        assert_eq!(wire_nanos(1, 57_600), 173_611);
    }

    #[test]
    fn opening_a_missing_port_says_so() {
        let err = SerialTransport::open("/dev/does-not-exist-nbh", 1_000_000).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("does not exist") && e.contains("/dev/does-not-exist-nbh")));
    }
}
