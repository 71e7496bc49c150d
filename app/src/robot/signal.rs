//! Ctrl-C and SIGTERM as a flag: the handler only sets an atomic (async-signal-safe); the control
//! loop reads it once per tick and stops cleanly (servos relaxed first, docs/robot.md §5).
//!
//! Guarantees: [`install`] is idempotent; the handler does nothing but one atomic store; no
//! `SA_RESTART`, so a blocking read returns early and the loop sees the flag within a tick or a
//! read timeout.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    SIGNAL.store(signal, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
}

/// Installs the handler for SIGINT and SIGTERM.
pub fn install() -> Result<(), String> {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value; the handler is an
        // `extern "C"` function that only stores to atomics, which is async-signal-safe.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(format!("cannot install the handler of signal {signal}: {}", std::io::Error::last_os_error()));
        }
    }
    Ok(())
}

/// A stop was asked for (Ctrl-C or SIGTERM).
pub fn stopping() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// The signal that asked for the stop (`SIGINT`, `SIGTERM`), for the report.
pub fn name() -> &'static str {
    match SIGNAL.load(Ordering::SeqCst) {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        _ => "no signal",
    }
}
