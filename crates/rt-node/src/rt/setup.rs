//! Making the calling thread fit for 1 kHz work: pin it to a core, give it SCHED_FIFO, lock
//! the process's memory. Each step is optional and may be refused (no CAP_SYS_NICE, a
//! container's limits); the node then runs with normal scheduling and says so once.

/// Which real-time measures to take; `Default` takes none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RtSetup {
    /// Core to pin the thread to.
    pub cpu: Option<usize>,
    /// SCHED_FIFO priority, 1..=99.
    pub fifo_priority: Option<i32>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page fault ever stalls a tick.
    pub lock_memory: bool,
}

/// What [`RtSetup::apply_to_current_thread`] achieved.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RtSetupReport {
    /// The measures the system refused, each with the reason, e.g.
    /// `"SCHED_FIFO priority 80: Operation not permitted"`.
    pub refused: Vec<String>,
}

impl RtSetup {
    /// Applies every requested measure to the calling thread, logs one warning listing what was
    /// refused (if anything), and carries on either way.
    pub fn apply_to_current_thread(&self) -> RtSetupReport {
        let mut report = RtSetupReport::default();
        // Always: a normal thread's sleeps may end up to 50 µs late by design (timer slack);
        // the tick wants its deadline. SCHED_FIFO threads have no slack anyway.
        // SAFETY: prctl with PR_SET_TIMERSLACK takes a plain integer and touches no memory.
        if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) } != 0 {
            report
                .refused
                .push(format!("timer slack: {}", std::io::Error::last_os_error()));
        }
        if let Some(cpu) = self.cpu {
            if let Err(reason) = pin_current_thread(cpu) {
                report
                    .refused
                    .push(format!("pinning to CPU {cpu}: {reason}"));
            }
        }
        if let Some(priority) = self.fifo_priority {
            if let Err(reason) = set_fifo_priority(priority) {
                report
                    .refused
                    .push(format!("SCHED_FIFO priority {priority}: {reason}"));
            }
        }
        if self.lock_memory {
            // SAFETY: mlockall takes only flags and touches no Rust-visible memory.
            if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
                report
                    .refused
                    .push(format!("mlockall: {}", std::io::Error::last_os_error()));
            }
        }
        if !report.refused.is_empty() {
            tracing::warn!(
                "real-time set-up refused, running with normal scheduling: {}",
                report.refused.join("; ")
            );
        }
        report
    }
}

fn pin_current_thread(cpu: usize) -> Result<(), std::io::Error> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput));
    }
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET stays in bounds (checked above);
    // the set outlives the call.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::pthread_setaffinity_np(
            libc::pthread_self(),
            core::mem::size_of::<libc::cpu_set_t>(),
            &set,
        )
    };
    match rc {
        0 => Ok(()),
        errno => Err(std::io::Error::from_raw_os_error(errno)),
    }
}

fn set_fifo_priority(priority: i32) -> Result<(), std::io::Error> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param for the duration of the call.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    match rc {
        0 => Ok(()),
        errno => Err(std::io::Error::from_raw_os_error(errno)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_request_is_reported_not_fatal() {
        // No machine has 1023 cores in this CPU set and priority 1000 is out of range, so both
        // must come back refused, each named, and the thread carries on.
        let report = std::thread::spawn(|| {
            RtSetup {
                cpu: Some(1023),
                fifo_priority: Some(1000),
                lock_memory: false,
            }
            .apply_to_current_thread()
        })
        .join()
        .unwrap();
        assert_eq!(report.refused.len(), 2, "{:?}", report.refused);
        assert!(report.refused[0].starts_with("pinning to CPU 1023"));
        assert!(report.refused[1].starts_with("SCHED_FIFO priority 1000"));
    }
}
