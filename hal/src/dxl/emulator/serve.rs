//! Serving an emulated chain in real time over any [`Transport`], and [`PtyEmulator`]: a
//! chain on a Linux pty that any serial client (nbh, the ROBOTIS SDK, Dynamixel Wizard)
//! can open.
//!
//! Wire time is charged as on a real bus: each received byte occupies the wire for 10 bits at
//! the chain's baud, each reply waits for the servo's Return Delay Time and is handed over
//! only when its last byte would have arrived. Guarantees: the serving loop checks its stop
//! flag at least every 5 ms, so a [`PtyEmulator`] stops promptly when dropped.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

use crate::dxl::transport::{SerialTransport, Transport, TransportError, wire_nanos};

use super::chain::{Chain, ChainConfig, ChainStats};

/// How long a receive waits before re-checking the stop flag.
const POLL: Duration = Duration::from_millis(5);

/// The last stretch before a reply is due is spun rather than slept: a sleep on a loaded
/// machine can overshoot by a millisecond, which would make replies late.
const SPIN_NS: u64 = 1_500_000;
/// Waits shorter than spin + this are spun entirely.
const SLEEP_SLACK_NS: u64 = 500_000;

/// Waits until `transport.now() >= t_ns`: sleeps while far away, then spins, because a
/// sleep overshoots by tens of µs (several bytes at 1 Mbaud). The spin is pure (no yield):
/// on a busy machine a yield can give the core away for a whole time slice.
fn pace_until<T: Transport>(transport: &T, t_ns: u64) {
    loop {
        let now = transport.now().as_nanos() as u64;
        if now >= t_ns {
            return;
        }
        let left = t_ns - now;
        if left > SPIN_NS + SLEEP_SLACK_NS {
            std::thread::sleep(Duration::from_nanos(left - SPIN_NS));
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Serves `chain` on `transport` until `stop` is set; logical chain time follows the
/// transport's clock.
pub fn serve<T: Transport>(transport: &mut T, chain: &mut Chain, stop: &AtomicBool) -> Result<(), TransportError> {
    let baud = chain.baud();
    let mut wire_free = 0u64;
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::Relaxed) {
        // A blocking read wakes within µs of the bytes' arrival; it only times out to check
        // the stop flag.
        let n = transport.receive(&mut buf, POLL)?;
        let now = transport.now().as_nanos() as u64;
        if n == 0 {
            chain.advance_to(now.max(chain.time_ns()));
            continue;
        }
        // A pty hands the bytes over at once; on a wire they take their transmit time, and
        // cannot start before the wire is free. Counting from when we saw them is
        // conservative: the pty's delivery delay is charged as bus time too.
        let end = now.max(wire_free).max(chain.time_ns()) + wire_nanos(n, baud);
        wire_free = end;
        for reply in chain.receive(&buf[..n], end) {
            let done = reply.start_ns + wire_nanos(reply.bytes.len(), baud);
            pace_until(transport, done);
            transport.send(&reply.bytes)?;
            chain.note_lateness((transport.now().as_nanos() as u64).saturating_sub(done));
            wire_free = done;
        }
    }
    Ok(())
}

/// A chain served on a fresh pty in a background thread. Dropping it stops the thread.
pub struct PtyEmulator {
    path: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<ChainStats, String>>>,
}

impl PtyEmulator {
    /// Creates the pty and starts serving `config`'s chain on it.
    pub fn spawn(config: &ChainConfig) -> Result<PtyEmulator, String> {
        let mut chain = Chain::new(config)?;
        let (master, slave) = TTYPort::pair().map_err(|e| format!("cannot create a pty pair: {e}"))?;
        let path = slave.name().ok_or("the pty has no device path")?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let baud = config.baud;
        let name = path.clone();
        let thread = std::thread::Builder::new()
            .name("dxl-emulator".into())
            .spawn(move || {
                // Keep the slave open: otherwise the master side reads EIO whenever no client
                // has the pty open (between two clients, or before the first).
                let _slave = slave;
                let mut transport = SerialTransport::from_port(master, format!("{name} (emulator side)"), baud);
                serve(&mut transport, &mut chain, &flag).map_err(|e| e.to_string())?;
                Ok(chain.stats())
            })
            .map_err(|e| format!("cannot start the emulator thread: {e}"))?;
        Ok(PtyEmulator { path, stop, thread: Some(thread) })
    }

    /// The device path clients open (e.g. `/dev/pts/7`).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// True once the serving thread ended by itself (an I/O error on the pty).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().is_none_or(|t| t.is_finished())
    }

    /// Stops serving and returns the chain's counters, or the error that ended serving.
    pub fn stop(mut self) -> Result<ChainStats, String> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<ChainStats, String> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take() {
            Some(handle) => handle.join().map_err(|_| "the emulator thread panicked".to_string())?,
            None => Err("already stopped".into()),
        }
    }
}

impl Drop for PtyEmulator {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.shutdown();
        }
    }
}
