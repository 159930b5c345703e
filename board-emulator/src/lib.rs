//! The board emulator: the encoder counter, PWM and amplifier boards of the
//! prototype, driving the NH-WMM physics (`nhwmm-robot`) in real time, served over
//! the link protocol on TCP and/or a pseudo-terminal. The binary
//! `nhwmm-board-emulator` is a command line around [`Emulator::start`].
//!
//! - Physics: a thread integrates the robot at a fixed rate (`rate` Hz), paced by
//!   the wall clock, with the torques the amplifiers deliver for the applied duty
//!   codes (held over each physics tick), then updates the counters. Tick `n`
//!   integrates `[n, n+1)/rate`; a command received during a tick applies from the
//!   next one. If the thread falls behind it runs the missed ticks back to back,
//!   so physics time keeps up with the wall clock.
//! - The link: each connection runs the protocol's board-side state machine
//!   (`nhwmm_protocol::board::BoardLink`, the code a firmware runs): handshake,
//!   sequence numbers, PWM checks, heartbeats and the watchdog (after the first PWM
//!   command of a session, a silence longer than `watchdog` puts the amplifiers at
//!   zero current, sends a fault frame and sets SAFE until the next hello). A
//!   resend (same sequence number) is answered again, not applied twice; an older
//!   command is ignored. [`Board`] is its [`Hardware`].

#![deny(missing_docs)]

use nalgebra::Vector2;
use nhwmm_boards::boards::{Amplifier, BoardConfig, JOINTS};
use nhwmm_boards::protocol::board::{BoardLink, Event, Hardware, Sample, Settings};
use nhwmm_boards::protocol::fault;
use nhwmm_boards::transport::{make_raw, Transport, TransportError};
use nhwmm_robot::kinematics::relative_joint_angles;
use nhwmm_robot::{Inputs, Integrator, Params, State};
use parking_lot::{Mutex, MutexGuard};
use std::net::{SocketAddr, TcpListener};
use std::os::fd::AsFd;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The robot's initial state of docs/model.md §3, case 1 (also the plant's default).
pub fn case1_state() -> State {
    nhwmm_robot::cases::CASES[0].pose.state()
}

/// The joint angles the encoders see: `[theta_R, theta_L, q_1, q_2]`.
pub fn encoder_angles(s: &State) -> [f64; JOINTS] {
    let (q1, q2) = relative_joint_angles(&s.q);
    [s.q[3], s.q[4], q1, q2]
}

/// What the emulator emulates and how fast.
#[derive(Debug, Clone)]
pub struct EmulatorConfig {
    /// the boards: encoders, amplifiers, link timing
    pub boards: BoardConfig,
    /// the robot's physical parameters
    pub params: Params,
    /// the robot's state at start (default: case 1's initial pose)
    pub initial: State,
    /// physics rate [Hz]
    pub rate: f64,
    /// longest internal Runge-Kutta step of the physics [s] (default: the plant's)
    pub max_substep: f64,
    /// the amplifiers go to zero current when no PWM command arrives for this long
    pub watchdog: Duration,
    /// period of unsolicited heartbeats; zero = none
    pub heartbeat: Duration,
    /// added to every counter (to start near the 32-bit wrap-around)
    pub count_offset: i32,
    /// log watchdog trips, ended connections and rejected frames to stderr
    pub verbose: bool,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        Self {
            boards: BoardConfig::default(),
            params: Params::default(),
            initial: case1_state(),
            rate: 1000.0,
            max_substep: nhwmm_robot::integrate::DEFAULT_MAX_SUBSTEP,
            watchdog: Duration::from_millis(250),
            heartbeat: Duration::from_millis(100),
            count_offset: 0,
            verbose: false,
        }
    }
}

impl EmulatorConfig {
    /// Checks every value; the error says which one is out of range.
    pub fn validate(&self) -> Result<(), String> {
        self.boards.validate()?;
        self.params.validate()?;
        if !(self.rate.is_finite() && (1.0..=100_000.0).contains(&self.rate)) {
            return Err(format!("rate = {} Hz must lie in 1..=100000", self.rate));
        }
        if !(self.max_substep.is_finite() && self.max_substep >= 1e-7) {
            return Err(format!(
                "max_substep = {} s must be at least 1e-7",
                self.max_substep
            ));
        }
        if self.watchdog.is_zero() {
            return Err("the watchdog timeout must be positive".into());
        }
        Ok(())
    }
}

struct BoardState {
    robot: State,
    tick: u32,
    applied: [i16; JOINTS],
    amps: [Amplifier; JOINTS],
    counts: [i32; JOINTS],
    faults: u64,
    last_fault: (u8, u32),
}

/// What a report carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardSnapshot {
    /// the encoder counters, `[theta_R, theta_L, q_1, q_2]`
    pub counts: [i32; JOINTS],
    /// the physics tick
    pub tick: u32,
    /// the amplifier commands in effect
    pub applied: [i16; JOINTS],
    /// the emulated robot's state
    pub robot: State,
}

/// The boards and the robot, shared by the physics thread and the link servers.
pub struct Board {
    cfg: EmulatorConfig,
    state: Mutex<BoardState>,
    /// frames received that failed to decode
    pub frame_errors: AtomicU64,
    /// PWM commands received
    pub commands: AtomicU64,
}

impl Board {
    /// The boards at `cfg.initial`, safe, with no session open.
    pub fn new(cfg: EmulatorConfig) -> Self {
        let counts = Self::counts_of(&cfg, &cfg.initial);
        Self {
            state: Mutex::new(BoardState {
                robot: cfg.initial,
                tick: 0,
                applied: [0; JOINTS],
                amps: [Amplifier::default(); JOINTS],
                counts,
                faults: 0,
                last_fault: (0, 0),
            }),
            cfg,
            frame_errors: AtomicU64::new(0),
            commands: AtomicU64::new(0),
        }
    }

    fn counts_of(cfg: &EmulatorConfig, s: &State) -> [i32; JOINTS] {
        let a = encoder_angles(s);
        std::array::from_fn(|j| cfg.boards.count(j, a[j]).wrapping_add(cfg.count_offset))
    }

    fn lock(&self) -> MutexGuard<'_, BoardState> {
        self.state.lock()
    }

    /// The configuration it runs with.
    pub fn config(&self) -> &EmulatorConfig {
        &self.cfg
    }

    fn snapshot_of(s: &BoardState) -> BoardSnapshot {
        BoardSnapshot {
            counts: s.counts,
            tick: s.tick,
            applied: s.applied,
            robot: s.robot,
        }
    }

    /// What a report would carry now.
    pub fn snapshot(&self) -> BoardSnapshot {
        Self::snapshot_of(&self.lock())
    }

    /// Number of hardware faults (physics failures) raised so far and the last one.
    pub fn faults(&self) -> (u64, (u8, u32)) {
        let s = self.lock();
        (s.faults, s.last_fault)
    }

    fn raise(s: &mut BoardState, code: u8, detail: u32) {
        s.faults += 1;
        s.last_fault = (code, detail);
    }

    /// Zero current on every channel (a handshake, the safe state).
    pub fn stop(&self) {
        self.lock().applied = [0; JOINTS];
    }

    /// Applies a PWM command; returns the sample the report carries.
    pub fn command(&self, duties: [i16; JOINTS]) -> BoardSnapshot {
        let mut s = self.lock();
        self.commands.fetch_add(1, Ordering::Relaxed);
        s.applied = duties;
        Self::snapshot_of(&s)
    }

    /// One physics tick of `dt`, all under the lock: a command is applied either
    /// before a tick starts or after it ended, so the tick a report carries says
    /// exactly from when its duty codes act.
    fn tick(&self, dt: f64) {
        let mut s = self.lock();
        let b = &self.cfg.boards;
        let applied = s.applied;
        let tau = std::array::from_fn::<f64, JOINTS, _>(|j| {
            let i = s.amps[j].step(
                b.current_of_duty(i32::from(applied[j])),
                b.amp_bandwidth,
                dt,
            );
            b.torque_per_amp(j) * i
        });
        let inputs = Inputs {
            tau: tau.into(),
            force: Vector2::zeros(),
        };
        let integrator = Integrator {
            max_substep: self.cfg.max_substep,
        };
        match integrator.step(&self.cfg.params, &s.robot, &inputs, dt) {
            Ok(state) => {
                s.robot = state;
                s.counts = Self::counts_of(&self.cfg, &state);
            }
            Err(e) => {
                // the connections' state machines see the fault and go safe
                if s.applied != [0; JOINTS] || s.faults == 0 {
                    s.applied = [0; JOINTS];
                    Self::raise(&mut s, fault::PHYSICS, 0);
                    eprintln!("physics failed ({e}): amplifiers at zero current");
                }
            }
        }
        s.tick = s.tick.wrapping_add(1);
        // hand the lock to a waiting link server: a physics thread running ticks
        // back to back (catching up) must not starve the replies
        MutexGuard::unlock_fair(s);
    }
}

/// Runs the physics at `cfg.rate` until `stop`.
fn physics_loop(board: &Board, stop: &AtomicBool) {
    let dt = 1.0 / board.cfg.rate;
    let period = Duration::from_secs_f64(dt);
    let mut anchor = Instant::now();
    let mut n: u32 = 0;
    while !stop.load(Ordering::Relaxed) {
        let target = anchor + period * n;
        let now = Instant::now();
        if target > now {
            std::thread::sleep(target - now);
        } else if now - target > period * 100 {
            // more than 100 ticks behind (the process was stopped): slip
            anchor = now;
            n = 0;
        }
        board.tick(dt);
        n = n.wrapping_add(1);
        if n == u32::MAX {
            anchor += period * n;
            n = 0;
        }
    }
}

/// One connection's view of the boards, for the protocol's state machine: PWM
/// commands go to the shared [`Board`], and its physics failures come back as faults.
struct Connection<'a> {
    board: &'a Board,
    seen_faults: u64,
}

impl Hardware for Connection<'_> {
    fn command(&mut self, duties: [i16; JOINTS]) -> Sample {
        let s = self.board.command(duties);
        Sample {
            counts: s.counts,
            tick: s.tick,
        }
    }
    fn stop(&mut self) {
        self.board.stop();
    }
    fn sample(&mut self) -> Sample {
        let s = self.board.snapshot();
        Sample {
            counts: s.counts,
            tick: s.tick,
        }
    }
    fn fault(&mut self) -> Option<(u8, u32)> {
        let (n, last) = self.board.faults();
        (n != std::mem::replace(&mut self.seen_faults, n)).then_some(last)
    }
}

/// The longest a connection waits for bytes before it runs the watchdog and the
/// heartbeat again.
const POLL: Duration = Duration::from_millis(2);

/// One connection: the protocol's board-side state machine over `link`; returns
/// when the peer closes or on `stop`.
fn serve(board: &Board, mut link: Transport, stop: &AtomicBool) {
    let cfg = &board.cfg;
    let micros = |d: Duration| u64::try_from(d.as_micros()).unwrap_or(u64::MAX);
    let settings = Settings {
        pwm_bits: u8::try_from(cfg.boards.pwm_bits).unwrap_or(0),
        watchdog_us: micros(cfg.watchdog),
        heartbeat_us: micros(cfg.heartbeat),
    };
    let origin = Instant::now();
    let mut proto = BoardLink::new(settings, 0);
    let mut hw = Connection {
        board,
        seen_faults: board.faults().0,
    };
    // what an event means for the counters and the log; false: the link is gone
    let emit = |link: &mut Transport, event: &Event, bytes: &[u8]| -> bool {
        if event.is_rejection() {
            board.frame_errors.fetch_add(1, Ordering::Relaxed);
        }
        if cfg.verbose {
            match event {
                Event::Rejected(e) => eprintln!("rejected frame: {e}"),
                Event::SessionOpened { nonce } => eprintln!("session opened (nonce {nonce:08x})"),
                Event::PeerFault { code, detail } => {
                    eprintln!("the gateway reports fault {code} ({detail})")
                }
                Event::WatchdogTripped { silent_ms } => eprintln!(
                    "watchdog: no PWM command for {silent_ms} ms, amplifiers at zero current"
                ),
                _ => {}
            }
        }
        bytes.is_empty()
            || link
                .write_all(bytes, Instant::now() + Duration::from_millis(200))
                .is_ok()
    };
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        while let Some(out) = proto.poll(micros(origin.elapsed()), &mut hw) {
            if !emit(&mut link, &out.event, out.bytes()) {
                return;
            }
        }
        let n = match link.read(&mut buf, Instant::now() + POLL) {
            Ok(n) => n,
            Err(TransportError::Timeout) => continue,
            Err(e) => {
                if cfg.verbose {
                    eprintln!("connection ended: {e}");
                }
                return;
            }
        };
        let now = micros(origin.elapsed());
        for &byte in buf.iter().take(n) {
            if let Some(out) = proto.receive(byte, now, &mut hw) {
                if !emit(&mut link, &out.event, out.bytes()) {
                    return;
                }
            }
        }
    }
}

fn tcp_loop(board: &Board, listener: TcpListener, stop: &AtomicBool) {
    use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
    while !stop.load(Ordering::Relaxed) {
        let ready = {
            let mut fds = [PollFd::new(listener.as_fd(), PollFlags::POLLIN)];
            poll(&mut fds, PollTimeout::from(20u16)).unwrap_or(0)
        };
        if ready == 0 {
            continue;
        }
        match listener.accept() {
            Ok((stream, peer)) => {
                if board.cfg.verbose {
                    eprintln!("tcp connection from {peer}");
                }
                match Transport::from_tcp(stream) {
                    Ok(t) => serve(board, t, stop),
                    Err(e) => eprintln!("cannot use the connection from {peer}: {e}"),
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => eprintln!("accept failed: {e}"),
        }
    }
}

/// A running emulator; dropping it stops every thread.
pub struct Emulator {
    board: Arc<Board>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    /// the TCP address it listens on, if any
    pub tcp_addr: Option<SocketAddr>,
    /// the pseudo-terminal a client opens as its serial device, if any
    pub pty_path: Option<PathBuf>,
}

impl Emulator {
    /// Starts the physics and the servers: TCP on `tcp` (e.g. `127.0.0.1:0` for a
    /// free port; see [`Self::tcp_addr`]) and/or a new pseudo-terminal (see
    /// [`Self::pty_path`]; a client opens that path as its serial device).
    pub fn start(cfg: EmulatorConfig, tcp: Option<&str>, pty: bool) -> Result<Self, String> {
        cfg.validate()?;
        let board = Arc::new(Board::new(cfg));
        let stop = Arc::new(AtomicBool::new(false));
        let mut threads = Vec::new();
        let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(name.into())
                .spawn(f)
                .map_err(|e| format!("cannot start the {name} thread: {e}"))
        };
        let mut tcp_addr = None;
        if let Some(addr) = tcp {
            let listener =
                TcpListener::bind(addr).map_err(|e| format!("cannot listen on {addr}: {e}"))?;
            listener
                .set_nonblocking(true)
                .map_err(|e| format!("cannot listen on {addr}: {e}"))?;
            tcp_addr = Some(listener.local_addr().map_err(|e| e.to_string())?);
            let (b, s) = (board.clone(), stop.clone());
            threads.push(spawn("tcp", Box::new(move || tcp_loop(&b, listener, &s)))?);
        }
        let mut pty_path = None;
        if pty {
            let p = nix::pty::openpty(None, None).map_err(|e| format!("openpty failed: {e}"))?;
            make_raw(p.slave.as_fd(), None).map_err(|e| format!("cannot make the pty raw: {e}"))?;
            let path = nix::unistd::ttyname(&p.slave).map_err(|e| format!("ttyname: {e}"))?;
            pty_path = Some(path);
            let master = std::fs::File::from(p.master);
            // keep our own slave descriptor open: the master then never reads EIO
            // between two clients
            let slave = p.slave;
            let (b, s) = (board.clone(), stop.clone());
            threads.push(spawn(
                "pty",
                Box::new(move || {
                    let _keep = slave;
                    let Ok(master) = master.try_clone() else {
                        return;
                    };
                    let Ok(t) = Transport::from_file(master) else {
                        return;
                    };
                    serve(&b, t, &s);
                }),
            )?);
        }
        let (b, s) = (board.clone(), stop.clone());
        threads.push(spawn("physics", Box::new(move || physics_loop(&b, &s)))?);
        Ok(Self {
            board,
            stop,
            threads,
            tcp_addr,
            pty_path,
        })
    }

    /// The emulated boards.
    pub fn board(&self) -> &Board {
        &self.board
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_physics_failure_reaches_the_connection_once_as_a_fault() {
        let board = Board::new(EmulatorConfig::default());
        let mut c = Connection {
            board: &board,
            seen_faults: 0,
        };
        assert_eq!(c.command([100, -100, 5, 0]).tick, 0);
        assert_eq!(board.snapshot().applied, [100, -100, 5, 0]);
        assert_eq!(c.fault(), None);
        {
            let mut s = board.lock();
            s.robot.q[0] = f64::NAN;
        }
        board.tick(1e-3);
        assert_eq!(board.snapshot().applied, [0; JOINTS]);
        assert_eq!(c.fault(), Some((fault::PHYSICS, 0)));
        assert_eq!(c.fault(), None);
    }

    #[test]
    fn counts_follow_the_robot_with_the_offset() {
        let cfg = EmulatorConfig {
            count_offset: i32::MAX,
            ..Default::default()
        };
        let board = Board::new(cfg.clone());
        let a = encoder_angles(&cfg.initial);
        let snap = board.snapshot();
        for (j, angle) in a.iter().enumerate() {
            assert_eq!(
                snap.counts[j],
                cfg.boards.count(j, *angle).wrapping_add(i32::MAX)
            );
        }
    }
}
