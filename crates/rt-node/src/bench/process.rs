//! Child processes of the harness: started from this very binary (`current_exe`), ended with
//! SIGTERM, their report read from their stdout; never left running (an [`OwnedChild`], killed
//! on drop).

use std::io::Read;
use std::process::{Command, Stdio};

use super::report::ProcessReport;
use crate::child::{OwnedChild, Termination, TERMINATE_GRACE};

/// One running child.
pub struct RoleProcess {
    name: String,
    child: OwnedChild,
}

impl RoleProcess {
    /// Starts `rt-node <args>` with stdout and stderr piped.
    pub fn spawn(name: &str, args: &[String]) -> anyhow::Result<Self> {
        let exe = std::env::current_exe()
            .map_err(|e| anyhow::anyhow!("cannot find the rt-node binary to start {name}: {e}"))?;
        let child = OwnedChild::spawn(
            Command::new(&exe)
                .args(args)
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped()),
        )
        .map_err(|e| anyhow::anyhow!("cannot start {name} ({}): {e}", exe.display()))?;
        Ok(Self {
            name: name.to_owned(),
            child,
        })
    }

    /// The child's process id.
    pub fn pid(&self) -> u32 {
        self.child.pid()
    }

    /// Fails with the child's last stderr line if it has already exited (a node that refused
    /// its config, say).
    pub fn ensure_running(&mut self) -> anyhow::Result<()> {
        if let Some(status) = self.child.try_status()? {
            let stderr = read_all(self.child.take_stderr());
            anyhow::bail!(
                "{} exited early ({status}): {}",
                self.name,
                last_line(&stderr)
            );
        }
        Ok(())
    }

    /// Sends SIGTERM, waits for the exit and returns the report the child printed.
    /// Ends a process that reports nothing (the monitor): SIGTERM, and an error if it does not
    /// exit in time or exits with a failure.
    pub fn stop(mut self) -> anyhow::Result<()> {
        match self.child.terminate(TERMINATE_GRACE)? {
            Termination::Exited(status) if status.success() => Ok(()),
            Termination::Exited(status) => {
                let stderr = read_all(self.child.take_stderr());
                anyhow::bail!("{} failed ({status}): {}", self.name, last_line(&stderr))
            }
            Termination::Killed => anyhow::bail!(
                "{} did not exit within {TERMINATE_GRACE:?} of SIGTERM",
                self.name
            ),
        }
    }

    pub fn finish(mut self) -> anyhow::Result<ProcessReport> {
        let status = match self.child.terminate(TERMINATE_GRACE)? {
            Termination::Exited(status) => status,
            Termination::Killed => anyhow::bail!(
                "{} did not exit within {TERMINATE_GRACE:?} of SIGTERM",
                self.name
            ),
        };
        let stdout = read_all(self.child.take_stdout());
        let stderr = read_all(self.child.take_stderr());
        match ProcessReport::find_in(&stdout) {
            Some(Ok(report)) => Ok(report),
            Some(Err(e)) => anyhow::bail!("{}: unreadable report: {e}", self.name),
            None => anyhow::bail!(
                "{} printed no report ({status}): {}",
                self.name,
                last_line(&stderr)
            ),
        }
    }
}

fn read_all(pipe: Option<impl Read>) -> String {
    let mut text = String::new();
    if let Some(mut pipe) = pipe {
        let _ = pipe.read_to_string(&mut text);
    }
    text
}

fn last_line(text: &str) -> &str {
    text.lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("(no output)")
}

/// Resident set size of process `pid`, KiB (`VmRSS` of /proc/<pid>/status).
pub fn resident_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}
