//! Best-effort real-time setup: `SCHED_FIFO` for the calling thread and `mlockall`.
//!
//! Guarantees: never fails. Each step that the OS refuses (usually for lack of privileges:
//! `CAP_SYS_NICE` / `RLIMIT_RTPRIO`, `CAP_IPC_LOCK` / `RLIMIT_MEMLOCK`) yields exactly one warning
//! in [`RtStatus::warnings`], saying what to change; the driver prints them once and runs on.
#![allow(unsafe_code)] // calls C or the kernel: see the `SAFETY` comment at each block

/// What to ask the OS for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RtOptions {
    /// `SCHED_FIFO` priority (1–99) for the driver thread, or `None` to keep the normal scheduler.
    pub fifo_priority: Option<i32>,
    /// Lock all current and future memory (`mlockall(MCL_CURRENT | MCL_FUTURE)`) and pre-fault
    /// the stack, so no page fault stalls a tick.
    pub lock_memory: bool,
}

impl Default for RtOptions {
    /// Priority 50 (a middle priority, as ros2_control and dora use) and locked memory.
    fn default() -> Self {
        Self { fifo_priority: Some(50), lock_memory: true }
    }
}

impl RtOptions {
    /// No real-time setup at all (tests, CI, laptops).
    pub const fn none() -> Self {
        Self { fifo_priority: None, lock_memory: false }
    }
}

/// What the OS granted.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RtStatus {
    /// The thread runs under `SCHED_FIFO`.
    pub sched_fifo: bool,
    /// Memory is locked.
    pub memory_locked: bool,
    /// One line per refused step, with what to do about it.
    pub warnings: Vec<String>,
}

/// Applies `options` to the calling thread and process; see the module docs.
pub fn enable_realtime(options: &RtOptions) -> RtStatus {
    let mut status = RtStatus::default();
    if let Some(priority) = options.fifo_priority {
        let param = libc::sched_param { sched_priority: priority };
        // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 {
            status.sched_fifo = true;
        } else {
            status.warnings.push(format!(
                "warning: could not switch to SCHED_FIFO priority {priority} ({}); running with \
                 the normal scheduler, expect more jitter. Run as root, grant CAP_SYS_NICE \
                 (setcap cap_sys_nice+ep <binary>) or raise `rtprio` in /etc/security/limits.conf",
                std::io::Error::last_os_error()
            ));
        }
    }
    if options.lock_memory {
        // SAFETY: plain syscall with flag arguments.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            status.memory_locked = true;
            prefault_stack();
        } else {
            status.warnings.push(format!(
                "warning: could not lock memory with mlockall ({}); page faults may delay ticks. \
                 Run as root, grant CAP_IPC_LOCK or raise `memlock` in /etc/security/limits.conf",
                std::io::Error::last_os_error()
            ));
        }
    }
    status
}

/// Touches 256 KiB of stack so its pages are resident (and locked) before the first tick.
fn prefault_stack() {
    let mut buf = [0_u8; 256 * 1024];
    for i in (0..buf.len()).step_by(4096) {
        buf[i] = 1;
    }
    std::hint::black_box(&buf);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_asks_for_nothing_and_reports_nothing() {
        let s = enable_realtime(&RtOptions::none());
        assert_eq!(s, RtStatus::default());
    }

    #[test]
    fn invalid_priority_warns_instead_of_failing() {
        // Priority 0 is invalid for SCHED_FIFO even for root, so this exercises the warning path.
        let s = enable_realtime(&RtOptions { fifo_priority: Some(0), lock_memory: false });
        assert!(!s.sched_fifo);
        assert_eq!(s.warnings.len(), 1);
        assert!(s.warnings[0].contains("SCHED_FIFO"), "{}", s.warnings[0]);
    }
}
