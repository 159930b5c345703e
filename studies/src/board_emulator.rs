//! The board emulator process (`nhwmm-board-emulator`, crate board-emulator/) for link-mode
//! runs: started on a free loopback port, killed when dropped.

use crate::error::{bail, Error, Result};
use crate::scenario::{InitialPose, Pulse, STEP};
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
    /// Starts `binary --tcp 127.0.0.1:0` with the robot at `pose` (and `pulse` on
    /// its end-effector, time counted from the first PWM command) and waits (at
    /// most `timeout`) for it to print `tcp ADDR` and `ready`. Its physics is
    /// triggered by the gateway's commands (the emulator's default clock), one
    /// tick of [`STEP`] per command.
    pub fn start(
        binary: &Path,
        pose: &InitialPose,
        pulse: Option<&Pulse>,
        timeout: Duration,
    ) -> Result<Self> {
        Self::start_stepped(binary, pose, pulse, STEP, timeout)
    }

    /// [`BoardEmulator::start`] for a run at the communication step `step` [s]: the
    /// emulator's physics tick (`--rate`, 1 kHz by default) is `step`, so each
    /// command advances the robot by one step, as the emulated boards do.
    pub fn start_stepped(
        binary: &Path,
        pose: &InitialPose,
        pulse: Option<&Pulse>,
        step: f64,
        timeout: Duration,
    ) -> Result<Self> {
        if !binary.exists() {
            bail!(
                "{} does not exist: build it with `cargo build --release -p nhwmm-board-emulator` (`nhwmm package` does)",
                binary.display()
            );
        }
        let mut cmd = Command::new(binary);
        cmd.args(["--tcp", "127.0.0.1:0"])
            .arg(format!("--x-c0={}", pose.x_c0))
            .arg(format!("--y-c0={}", pose.y_c0))
            .arg(format!("--phi0={}", pose.phi0))
            .arg(format!("--theta-10={}", pose.theta_10))
            .arg(format!("--theta-20={}", pose.theta_20));
        if step != STEP {
            cmd.arg(format!("--rate={}", 1.0 / step));
        }
        if let Some(p) = pulse {
            cmd.arg(format!("--f-dist-x={}", p.f_x))
                .arg(format!("--f-dist-y={}", p.f_y))
                .arg(format!("--t-dist={}", p.t))
                .arg(format!("--T-dist={}", p.duration));
        }
        let mut child = cmd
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
