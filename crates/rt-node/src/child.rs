//! A child process that cannot outlive its owner. `demo`'s node and replay, the latency
//! bench's roles and the integration tests' `rt-node`s all run as an [`OwnedChild`]: dropped
//! while still running (an error path, a panicking test), it is SIGKILLed and reaped, so no
//! orphan keeps publishing on a service after its owner is gone. A clean stop is
//! [`OwnedChild::terminate`]: SIGTERM, which every long-running command handles by shutting
//! down, then SIGKILL if the child is still there after a grace period.
//!
//! Public only because the integration tests under `tests/` run the binary the same way; it is
//! not part of what a controller uses.

use std::io;
use std::process::{Child, ChildStderr, ChildStdout, Command, ExitStatus};
use std::time::{Duration, Instant};

/// How long a command may take to finish its shutdown after SIGTERM (print its report,
/// release its iceoryx2 ports) before it is SIGKILLed.
pub const TERMINATE_GRACE: Duration = Duration::from_secs(10);

/// How often a wait with a deadline looks at the child.
const POLL_PERIOD: Duration = Duration::from_millis(5);

/// A running child, killed and reaped on drop unless it has already been reaped.
#[derive(Debug)]
pub struct OwnedChild {
    child: Child,
    /// Set once the child is reaped; its pid may then belong to another process, so no signal
    /// is sent after that.
    status: Option<ExitStatus>,
}

/// How a child ended after [`OwnedChild::terminate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// It exited within the grace period, with this status.
    Exited(ExitStatus),
    /// It ignored SIGTERM for the whole grace period and was SIGKILLed (and reaped).
    Killed,
}

impl OwnedChild {
    /// Starts `command` (its stdio as the caller set it up).
    pub fn spawn(command: &mut Command) -> io::Result<Self> {
        Ok(Self {
            child: command.spawn()?,
            status: None,
        })
    }

    /// The child's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends `signal` (`libc::SIGTERM`, `SIGINT`, `SIGKILL`, ...), unless the child has been
    /// reaped already.
    pub fn signal(&self, signal: libc::c_int) {
        if self.status.is_none() {
            // SAFETY: kill(2) has no memory effects; the pid is our own child's, not yet
            // reaped, so it cannot have been reused by another process.
            unsafe { libc::kill(self.child.id() as libc::pid_t, signal) };
        }
    }

    /// The exit status if the child has ended (reaping it), `None` while it runs.
    pub fn try_status(&mut self) -> io::Result<Option<ExitStatus>> {
        if self.status.is_none() {
            self.status = self.child.try_wait()?;
        }
        Ok(self.status)
    }

    /// Waits up to `timeout` for the child to end; `None` if it is still running then.
    pub fn wait_timeout(&mut self, timeout: Duration) -> io::Result<Option<ExitStatus>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.try_status()? {
                return Ok(Some(status));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            std::thread::sleep(POLL_PERIOD);
        }
    }

    /// SIGTERM, then up to `grace` for the child to exit, then SIGKILL; reaped either way.
    pub fn terminate(&mut self, grace: Duration) -> io::Result<Termination> {
        self.signal(libc::SIGTERM);
        match self.wait_timeout(grace)? {
            Some(status) => Ok(Termination::Exited(status)),
            None => {
                self.kill()?;
                Ok(Termination::Killed)
            }
        }
    }

    /// SIGKILL and reap; the status is the one it had if it had already ended.
    pub fn kill(&mut self) -> io::Result<ExitStatus> {
        self.signal(libc::SIGKILL);
        let status = self.child.wait()?;
        self.status = Some(status);
        Ok(status)
    }

    /// The read end of the child's stdout, if it was piped and not taken before.
    pub fn take_stdout(&mut self) -> Option<ChildStdout> {
        self.child.stdout.take()
    }

    /// The read end of the child's stderr, if it was piped and not taken before.
    pub fn take_stderr(&mut self) -> Option<ChildStderr> {
        self.child.stderr.take()
    }
}

impl Drop for OwnedChild {
    fn drop(&mut self) {
        if self.status.is_none() {
            let _ = self.kill();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt as _;

    fn sleeper() -> OwnedChild {
        OwnedChild::spawn(Command::new("sleep").arg("30")).expect("sleep starts")
    }

    fn is_alive(pid: u32) -> bool {
        // A reaped child's /proc entry is gone (a zombie's would say "Z").
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|stat| !stat.contains(") Z "))
    }

    #[test]
    fn dropping_a_running_child_kills_and_reaps_it() {
        let child = sleeper();
        let pid = child.pid();
        assert!(is_alive(pid));
        drop(child);
        assert!(!is_alive(pid));
    }

    #[test]
    fn terminate_reports_the_exit_on_sigterm() {
        let mut child = sleeper();
        let ended = child.terminate(TERMINATE_GRACE).unwrap();
        assert_eq!(
            ended,
            Termination::Exited(ExitStatus::from_raw(libc::SIGTERM))
        );
    }

    #[test]
    fn terminate_kills_a_child_that_ignores_sigterm() {
        let mut child = OwnedChild::spawn(
            Command::new("sh")
                .args(["-c", "trap '' TERM; echo ready; sleep 30"])
                .stdout(std::process::Stdio::piped()),
        )
        .unwrap();
        // The trap is set once the child has printed.
        let mut ready = [0u8; 6];
        std::io::Read::read_exact(&mut child.take_stdout().unwrap(), &mut ready).unwrap();
        let pid = child.pid();
        assert_eq!(
            child.terminate(Duration::from_millis(100)).unwrap(),
            Termination::Killed
        );
        assert!(!is_alive(pid));
    }

    #[test]
    fn wait_timeout_gives_none_while_running_and_the_status_after() {
        let mut child = sleeper();
        assert_eq!(child.wait_timeout(Duration::from_millis(20)).unwrap(), None);
        child.signal(libc::SIGINT);
        let status = child.wait_timeout(TERMINATE_GRACE).unwrap().unwrap();
        assert_eq!(status.signal(), Some(libc::SIGINT));
        // Reaped: no signal goes to a pid that may be someone else's now.
        child.signal(libc::SIGKILL);
        assert_eq!(child.kill().unwrap(), status);
    }
}
