//! The byte pipe under the protocol: the [`Transport`] trait and two implementations, the
//! [`SerialTransport`] over a real port or pty (`serialport`, default features off) and the
//! thread-safe in-memory [`memory_pair`]. The deterministic, logical-time transport with an
//! emulator inside is [`crate::dxl::emulator::EmulatedLink`].
//!
//! Guarantees: `receive` never blocks longer than its timeout (the caller owns the
//! per-packet deadline; serialport's own timeout restarts per chunk); every error says which
//! port, what failed and what to check.

use std::collections::VecDeque;
use std::fmt;
use std::io::{self, Read, Write};
use std::path::Path;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};

/// A half-duplex byte pipe with a clock.
///
/// The clock is wall time for real ports and logical time for emulated links, so the bus
/// master measures cycles and deadlines the same way in both.
pub trait Transport {
    /// Transmits all of `bytes`. May return before they have left the wire (USB adapters,
    /// ptys); callers that wait for replies add the transmit time themselves.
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
    /// Waits until `now() >= t` (sleeps on real ports, advances logical time on emulated ones).
    fn wait_until(&mut self, t: Duration);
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
        SerialTransport { port, name, baud, timeout: Duration::from_millis(1), epoch: Instant::now() }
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
        self.port.write_all(bytes).map_err(|e| self.io("write", e))?;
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
        let now = self.now();
        if t > now {
            std::thread::sleep(t - now);
        }
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

impl SerialTransport {
    fn receive_once(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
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

#[derive(Default)]
struct MemoryShared {
    /// Bytes in flight towards end 0 and end 1.
    queues: [VecDeque<u8>; 2],
    closed: [bool; 2],
}

/// One end of an in-memory, thread-safe byte pipe (wall-clock timeouts, no wire charging).
/// Use it to run a served emulator in another thread against the real bus master code.
pub struct MemoryPort {
    shared: Arc<(Mutex<MemoryShared>, Condvar)>,
    end: usize,
    baud: u32,
    epoch: Instant,
}

/// Two connected in-memory ends: what one sends, the other receives.
pub fn memory_pair(baud: u32) -> (MemoryPort, MemoryPort) {
    let shared = Arc::new((Mutex::new(MemoryShared::default()), Condvar::new()));
    let epoch = Instant::now();
    let a = MemoryPort { shared: Arc::clone(&shared), end: 0, baud, epoch };
    let b = MemoryPort { shared, end: 1, baud, epoch };
    (a, b)
}

impl MemoryPort {
    fn disconnected(&self) -> TransportError {
        TransportError::Disconnected { port: self.describe() }
    }
}

impl Drop for MemoryPort {
    fn drop(&mut self) {
        let (lock, cvar) = &*self.shared;
        if let Ok(mut shared) = lock.lock() {
            shared.closed[self.end] = true;
        }
        cvar.notify_all();
    }
}

impl Transport for MemoryPort {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let (lock, cvar) = &*self.shared;
        let mut shared = lock.lock().map_err(|_| self.disconnected())?;
        if shared.closed[1 - self.end] {
            return Err(self.disconnected());
        }
        shared.queues[1 - self.end].extend(bytes.iter().copied());
        cvar.notify_all();
        Ok(())
    }

    fn receive(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let (lock, cvar) = &*self.shared;
        let deadline = Instant::now() + timeout;
        let mut shared = lock.lock().map_err(|_| self.disconnected())?;
        loop {
            if !shared.queues[self.end].is_empty() {
                let n = buf.len().min(shared.queues[self.end].len());
                for (slot, byte) in buf.iter_mut().zip(shared.queues[self.end].drain(..n)) {
                    *slot = byte;
                }
                return Ok(n);
            }
            if shared.closed[1 - self.end] {
                return Err(self.disconnected());
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(0);
            }
            shared = cvar.wait_timeout(shared, deadline - now).map_err(|_| self.disconnected())?.0;
        }
    }

    fn discard_input(&mut self) -> Result<(), TransportError> {
        let (lock, _) = &*self.shared;
        let mut shared = lock.lock().map_err(|_| self.disconnected())?;
        shared.queues[self.end].clear();
        Ok(())
    }

    fn baud(&self) -> u32 {
        self.baud
    }

    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn wait_until(&mut self, t: Duration) {
        let now = self.now();
        if t > now {
            std::thread::sleep(t - now);
        }
    }

    fn describe(&self) -> String {
        format!("memory pipe end {}", self.end)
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
    fn memory_pair_delivers_and_times_out() {
        let (mut a, mut b) = memory_pair(1_000_000);
        a.send(&[1, 2, 3]).expect("send");
        let mut buf = [0u8; 8];
        assert_eq!(b.receive(&mut buf, Duration::from_millis(10)).expect("receive"), 3);
        assert_eq!(&buf[..3], &[1, 2, 3]);
        assert_eq!(b.receive(&mut buf, Duration::from_millis(1)).expect("receive"), 0);
        drop(a);
        assert!(matches!(b.receive(&mut buf, Duration::from_millis(1)), Err(TransportError::Disconnected { .. })));
    }

    #[test]
    fn opening_a_missing_port_says_so() {
        let err = SerialTransport::open("/dev/does-not-exist-nbh", 1_000_000).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("does not exist") && e.contains("/dev/does-not-exist-nbh")));
    }
}
