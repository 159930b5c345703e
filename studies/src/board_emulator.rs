//! The board emulator process (`nhwmm-board-emulator`, crate board-emulator/) for link-mode
//! runs: started on a free loopback port, killed when dropped.

use crate::error::{bail, Error, Result};
use crate::scenario::InitialPose;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// A running emulator; dropping it kills and reaps the process.
pub struct BoardEmulator {
    child: Child,
    /// `host:port` it listens on
    pub addr: String,
}

impl BoardEmulator {
    /// Starts `binary --tcp 127.0.0.1:0` with the robot at `pose` and waits (at most
    /// `timeout`) for it to print `tcp ADDR` and `ready`.
    pub fn start(binary: &Path, pose: &InitialPose, timeout: Duration) -> Result<Self> {
        if !binary.exists() {
            bail!(
                "{} does not exist: build it with `cargo build --release -p nhwmm-board-emulator` (`nhwmm package` does)",
                binary.display()
            );
        }
        let mut child = Command::new(binary)
            .args(["--tcp", "127.0.0.1:0"])
            .arg(format!("--x-c0={}", pose.x_c0))
            .arg(format!("--y-c0={}", pose.y_c0))
            .arg(format!("--phi0={}", pose.phi0))
            .arg(format!("--theta-10={}", pose.theta_10))
            .arg(format!("--theta-20={}", pose.theta_20))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(Error::io(format!("cannot start {}", binary.display())))?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| Error::Invalid("no stdout".into()))?;
        // the emulator is killed on every path out of here (Drop)
        let mut emulator = Self {
            child,
            addr: String::new(),
        };
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            let line = match rx.recv_timeout(left) {
                Ok(l) => l,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    bail!("the board emulator did not report `ready` within {timeout:?}")
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    bail!("the board emulator exited before it was ready")
                }
            };
            if let Some(a) = line.strip_prefix("tcp ") {
                emulator.addr = a.trim().to_owned();
            } else if line.trim() == "ready" {
                if emulator.addr.is_empty() {
                    bail!("the board emulator reported no tcp address");
                }
                return Ok(emulator);
            }
        }
    }

    /// The emulator's process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }
}

impl Drop for BoardEmulator {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
