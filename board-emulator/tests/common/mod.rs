//! Shared helpers of the link tests: the emulator as a child process (killed on
//! drop, and told to exit by itself after a while in any case), and the gateway
//! model driven through its `Model` implementation.
#![allow(dead_code)]

use fmi_layer::{IntVar, Logger, Model, RealVar, Values};
use nhwmm_boards::variables::{model_info, VAR};
use nhwmm_boards::Gateway;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

pub struct EmulatorProcess {
    pub child: Child,
    pub tcp: Option<String>,
    pub pty: Option<String>,
}

impl EmulatorProcess {
    /// Starts `nhwmm-board-emulator` with `args` and waits (at most 10 s) for `ready`.
    pub fn spawn(args: &[&str]) -> Self {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_nhwmm-board-emulator"));
        cmd.args(args)
            .args(["--exit-after", "60", "--max-substep", "1e-3"]);
        if !args.contains(&"--watchdog") {
            // a loaded test machine can stall a test for a while: only the
            // watchdog tests want a short one
            cmd.args(["--watchdog", "2"]);
        }
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start the emulator");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let (mut tcp, mut pty) = (None, None);
        loop {
            let line = rx
                .recv_timeout(Duration::from_secs(10))
                .expect("the emulator did not say ready within 10 s");
            if let Some(a) = line.strip_prefix("tcp ") {
                tcp = Some(a.to_owned());
            } else if let Some(p) = line.strip_prefix("pty ") {
                pty = Some(p.to_owned());
            } else if line == "ready" {
                break;
            }
        }
        Self { child, tcp, pty }
    }

    pub fn pid(&self) -> nix::unistd::Pid {
        nix::unistd::Pid::from_raw(self.child.id() as i32)
    }

    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for EmulatorProcess {
    fn drop(&mut self) {
        self.kill();
    }
}

/// The gateway's values with link-mode settings.
pub fn link_values(link: &str, real_time: bool, timeout: f64) -> Values {
    let mut v = Values::from_starts(&model_info());
    v.set_integer(VAR.parameters.mode.code(), 1);
    v.set_string(VAR.parameters.link, link);
    v.set_boolean(VAR.parameters.real_time, real_time);
    v.set_real(VAR.parameters.timeout, timeout);
    v
}

pub struct Driver {
    pub v: Values,
    pub g: Gateway,
    pub t: f64,
    pub h: f64,
}

pub const CMD: [RealVar; 4] = [
    VAR.inputs.tau_R_cmd,
    VAR.inputs.tau_L_cmd,
    VAR.inputs.tau_1_cmd,
    VAR.inputs.tau_2_cmd,
];
pub const ENC: [RealVar; 4] = [
    VAR.outputs.theta_R_enc,
    VAR.outputs.theta_L_enc,
    VAR.outputs.q_1_enc,
    VAR.outputs.q_2_enc,
];
pub const COUNT: [IntVar; 4] = [
    VAR.outputs.count_R,
    VAR.outputs.count_L,
    VAR.outputs.count_1,
    VAR.outputs.count_2,
];
pub const DUTY: [IntVar; 4] = [
    VAR.outputs.duty_R,
    VAR.outputs.duty_L,
    VAR.outputs.duty_1,
    VAR.outputs.duty_2,
];

impl Driver {
    pub fn new(mut v: Values) -> Result<Self, String> {
        let mut g = Gateway::configure(&mut v, 0.0, &Logger::silent())?;
        g.start(&mut v, &Logger::silent())?;
        Ok(Self {
            v,
            g,
            t: 0.0,
            h: 1e-3,
        })
    }

    pub fn command(&mut self, tau: [f64; 4]) {
        for (var, x) in CMD.iter().zip(tau) {
            self.v.set_real(*var, x);
        }
    }

    pub fn step(&mut self) -> Result<(), String> {
        self.g
            .do_step(&mut self.v, self.t, self.h, &Logger::silent())?;
        self.t += self.h;
        Ok(())
    }

    pub fn counts(&self) -> [i32; 4] {
        COUNT.map(|c| self.v.integer(c))
    }

    pub fn duties(&self) -> [i32; 4] {
        DUTY.map(|c| self.v.integer(c))
    }

    pub fn angles(&self) -> [f64; 4] {
        ENC.map(|c| self.v.real(c))
    }

    pub fn frame_errors(&self) -> i32 {
        self.v.integer(VAR.outputs.frame_errors)
    }
}
