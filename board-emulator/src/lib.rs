//! The board emulator: the encoder counter, PWM and amplifier boards of the
//! prototype, driving the NH-WMM physics (`nhwmm-robot`) in real time, served over
//! the link protocol on TCP and/or a pseudo-terminal. The binary
//! `nhwmm-board-emulator` is a command line around [`Emulator::start`].
//!
//! - Physics: the robot is integrated one tick (`1/rate` s) at a time with the
//!   torques the amplifiers deliver for the applied duty codes (held over the tick),
//!   then the counters are updated. When the ticks happen is the [`Clock`]:
//!   - [`Clock::Triggered`] (default), like a board sampled by its host: each new
//!     PWM command is answered with the counters as they are (the sample), its duty
//!     codes are applied, and the physics advances exactly one tick. The robot's
//!     time is then the number of commands, whatever the scheduling of either
//!     process: no step sees 0 or 2 ticks.
//!   - [`Clock::FreeRunning`]: a thread ticks at `rate` Hz on its own clock
//!     (absolute-time sleeps); a command received during a tick applies from the
//!     next one. If the thread falls behind it runs the missed ticks back to back.
//!     Its drift from the commands is measured ([`Board::clock_stats`]).
//! - Disturbance: with a [`Pulse`] (case 2), the force acts on the end-effector
//!   over the ticks whose start time, counted from the first PWM command, lies in
//!   the pulse (docs/model.md §2, [`Pulse::force_at`]).
//! - The link: each connection runs the protocol's board-side state machine
//!   (`nhwmm_protocol::board::BoardLink`, the code a firmware runs): handshake,
//!   sequence numbers, PWM checks, heartbeats and the watchdog (after the first PWM
//!   command of a session, a silence longer than `watchdog` puts the amplifiers at
//!   zero current, sends a fault frame and sets SAFE until the next hello). A
//!   resend (same sequence number) is answered again, not applied twice; an older
//!   command is ignored. [`Board`] is its [`Hardware`], through one `Connection`
//!   per link. Every handshake opens a session afresh ([`Board::reset`]): the robot
//!   back at its initial state, the tick at zero, so each run against a running
//!   emulator starts like the first.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

use nalgebra::Vector2;
use nhwmm_boards::boards::{Amplifier, BoardConfig, JOINTS};
use nhwmm_boards::protocol::board::{BoardLink, Event, Hardware, Sample, Settings};
use nhwmm_boards::protocol::fault;
use nhwmm_boards::realtime::{
    make_current_thread_realtime, wait_until, Mono, RtRequest, DEFAULT_SPIN,
};
use nhwmm_boards::transport::{make_raw, Transport, TransportError};
pub use nhwmm_robot::cases::Pulse;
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

/// When the physics ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Clock {
    /// one tick per new PWM command, right after its report (a board sampled by its host)
    #[default]
    Triggered,
    /// `rate` ticks a second on the emulator's own clock
    FreeRunning,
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
    /// when the physics ticks
    pub clock: Clock,
    /// a disturbance force on the end-effector (case 2)
    pub pulse: Option<Pulse>,
    /// real-time treatment of the physics and link threads
    pub rt: RtRequest,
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
            clock: Clock::default(),
            pulse: None,
            rt: RtRequest {
                spin: DEFAULT_SPIN,
                ..RtRequest::default()
            },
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
        if let Some(p) = &self.pulse {
            p.check()?;
        }
        if self.rt.priority > 99 {
            return Err(format!(
                "the real-time priority {} must lie in 0..=99",
                self.rt.priority
            ));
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
    /// the tick of the first PWM command (time zero of the pulse) and of the last
    first_command_tick: Option<u32>,
    last_command_tick: Option<u32>,
    /// commands after the first, by the ticks since the one before: 0, 1, 2, 3 or more
    ticks_between_commands: [u64; 4],
}

/// How the physics clock kept up with the commands (see [`Board::clock_stats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClockStats {
    /// new PWM commands applied
    pub commands: u64,
    /// physics ticks from the first command to the last
    pub ticks: u64,
    /// commands after the first, by the ticks since the one before: 0, 1, 2, 3 or more
    pub ticks_between_commands: [u64; 4],
}

impl ClockStats {
    /// Ticks the physics ran ahead of the commands (negative: behind): zero in
    /// triggered mode.
    pub fn drift_ticks(&self) -> i64 {
        let ticks = i64::try_from(self.ticks).unwrap_or(i64::MAX);
        let intervals = i64::try_from(self.commands.saturating_sub(1)).unwrap_or(i64::MAX);
        ticks - intervals
    }

    /// The drift per command interval, in parts per million.
    pub fn drift_ppm(&self) -> f64 {
        let intervals = self.commands.saturating_sub(1);
        if intervals == 0 {
            0.0
        } else {
            self.drift_ticks() as f64 / intervals as f64 * 1e6
        }
    }

    /// One line: commands, drift and the histogram.
    pub fn describe(&self) -> String {
        let [a, b, c, d] = self.ticks_between_commands;
        format!(
            "{} commands, physics {:+} ticks ahead of them ({:+.1} ppm); ticks between commands: 0: {a}, 1: {b}, 2: {c}, 3+: {d}",
            self.commands,
            self.drift_ticks(),
            self.drift_ppm()
        )
    }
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
                first_command_tick: None,
                last_command_tick: None,
                ticks_between_commands: [0; 4],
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

    /// Back to the start, for a new session: the robot at `cfg.initial` (and the
    /// pulse's time zero at the session's first command), the counters, the tick,
    /// the amplifiers and the clock statistics as [`Board::new`] makes them; the
    /// fault count goes on (each connection reports the faults raised after it
    /// began). So every session (each `nhwmm run --link` against one emulator)
    /// starts like the first.
    pub fn reset(&self) {
        let mut s = self.lock();
        s.robot = self.cfg.initial;
        s.tick = 0;
        s.applied = [0; JOINTS];
        s.amps = [Amplifier::default(); JOINTS];
        s.counts = Self::counts_of(&self.cfg, &self.cfg.initial);
        s.first_command_tick = None;
        s.last_command_tick = None;
        s.ticks_between_commands = [0; 4];
    }

    /// Zero current on every channel (a handshake, the safe state).
    pub fn stop(&self) {
        self.lock().applied = [0; JOINTS];
    }

    /// Applies a new PWM command; returns the sample the report carries: the
    /// counters before the command acts. In triggered mode the caller then runs
    /// [`Self::trigger`].
    pub fn command(&self, duties: [i16; JOINTS]) -> BoardSnapshot {
        let mut s = self.lock();
        self.commands.fetch_add(1, Ordering::Relaxed);
        s.applied = duties;
        let tick = s.tick;
        if let Some(last) = s.last_command_tick {
            let n = usize::try_from(tick.wrapping_sub(last)).unwrap_or(usize::MAX);
            if let Some(bin) = s.ticks_between_commands.get_mut(n.min(3)) {
                *bin += 1;
            }
        }
        s.first_command_tick.get_or_insert(tick);
        s.last_command_tick = Some(tick);
        Self::snapshot_of(&s)
    }

    /// Triggered mode: the physics advances exactly one period, after a new
    /// command's report has gone out.
    pub fn trigger(&self) {
        let mut s = self.lock();
        self.advance(&mut s, 1.0 / self.cfg.rate);
    }

    /// How the physics clock kept up with the commands, so far.
    pub fn clock_stats(&self) -> ClockStats {
        let s = self.lock();
        let ticks = match (s.first_command_tick, s.last_command_tick) {
            (Some(a), Some(b)) => u64::from(b.wrapping_sub(a)),
            _ => 0,
        };
        let bins = s.ticks_between_commands;
        ClockStats {
            commands: bins.iter().sum::<u64>() + u64::from(s.first_command_tick.is_some()),
            ticks,
            ticks_between_commands: bins,
        }
    }

    /// One free-running physics tick of `dt`, all under the lock: a command is
    /// applied either before a tick starts or after it ended, so the tick a report
    /// carries says exactly from when its duty codes act.
    fn tick(&self, dt: f64) {
        let mut s = self.lock();
        self.advance(&mut s, dt);
        // hand the lock to a waiting link server: a physics thread running ticks
        // back to back (catching up) must not starve the replies
        MutexGuard::unlock_fair(s);
    }

    /// The physics over one tick of `dt` from `s.tick`, with the pulse's force
    /// if the tick starts within it (time zero: the first command's tick).
    fn advance(&self, s: &mut BoardState, dt: f64) {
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
        let force = match (&self.cfg.pulse, s.first_command_tick) {
            (Some(p), Some(first)) => p.force_at(f64::from(s.tick.wrapping_sub(first)) * dt, dt),
            _ => Vector2::zeros(),
        };
        let inputs = Inputs {
            tau: tau.into(),
            force,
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
                    Self::raise(s, fault::PHYSICS, 0);
                    eprintln!("physics failed ({e}): amplifiers at zero current");
                }
            }
        }
        s.tick = s.tick.wrapping_add(1);
    }
}

/// Applies the configured real-time treatment to the calling thread; says so once
/// (on stderr) if any of it was refused.
fn realtime_thread(board: &Board, name: &str) {
    let rt = &board.cfg.rt;
    if rt.priority == 0 && rt.cpu.is_none() {
        return;
    }
    let outcome = make_current_thread_realtime(rt);
    if outcome.is_degraded() || board.cfg.verbose {
        eprintln!("{name} thread: {}", outcome.describe());
    }
}

/// How long a thread spins before an expected event: the configured spin, at most
/// a quarter of the period (so the windows around consecutive events never meet and
/// the thread sleeps at least half of each period).
fn spinning(cfg: &EmulatorConfig) -> Duration {
    cfg.rt.spin.min(Duration::from_secs_f64(0.25 / cfg.rate))
}

/// Free-running: runs the physics at `cfg.rate` until `stop`, each tick at its
/// absolute deadline. (Triggered: the link servers tick, each connection runs its
/// own watchdog, and there is no physics thread.)
fn physics_loop(board: &Board, stop: &AtomicBool) {
    realtime_thread(board, "physics");
    let dt = 1.0 / board.cfg.rate;
    let mut anchor = Mono::now();
    let mut n: u32 = 0;
    while !stop.load(Ordering::Relaxed) {
        let target = anchor.offset(f64::from(n) * dt);
        let now = Mono::now();
        if target > now {
            wait_until(target, spinning(&board.cfg));
        } else if now.since(target).as_secs_f64() > 100.0 * dt {
            // more than 100 ticks behind (the process was stopped): slip
            anchor = now;
            n = 0;
        }
        board.tick(dt);
        n = n.wrapping_add(1);
        if n == 1 << 30 {
            anchor = anchor.offset(f64::from(n) * dt);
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
    fn open_session(&mut self) {
        self.board.reset();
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
    let triggered = cfg.clock == Clock::Triggered;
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
    // the host commands once a period: from `spin` before the next command is due
    // to `spin` after, wait for it spinning (a sleeping thread wakes late)
    let period = Duration::from_secs_f64(1.0 / cfg.rate);
    let spin = spinning(cfg);
    let mut next_due: Option<Instant> = None;
    let mut buf = [0u8; 512];
    while !stop.load(Ordering::Relaxed) {
        while let Some(out) = proto.poll(micros(origin.elapsed()), &mut hw) {
            if !emit(&mut link, &out.event, out.bytes()) {
                return;
            }
        }
        let now = Instant::now();
        let (spin_until, until) = match next_due.filter(|_| !spin.is_zero()) {
            Some(due) if now + spin < due => (None, (due - spin).min(now + POLL)),
            Some(due) if now < due + spin => (Some(due + spin), now + POLL),
            _ => (None, now + POLL),
        };
        let n = match link.read_spinning(&mut buf, spin_until, until) {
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
                if matches!(out.event, Event::Command { .. }) {
                    next_due = Some(Instant::now() + period);
                    // the physics advances one tick once the command's report is out
                    if triggered {
                        board.trigger();
                    }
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
                    Ok(t) => {
                        serve(board, t, stop);
                        if board.cfg.verbose {
                            eprintln!("tcp connection ended: {}", board.clock_stats().describe());
                        }
                    }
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
            threads.push(spawn(
                "tcp",
                Box::new(move || {
                    realtime_thread(&b, "tcp");
                    tcp_loop(&b, listener, &s)
                }),
            )?);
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
                    realtime_thread(&b, "pty");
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
        if board.cfg.clock == Clock::FreeRunning {
            let (b, s) = (board.clone(), stop.clone());
            threads.push(spawn("physics", Box::new(move || physics_loop(&b, &s)))?);
        }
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

    /// Triggered mode, end to end over TCP with the gateway's link: 10,000 frames
    /// as fast as they go, and every report is exactly one physics period after the
    /// one before (the physics advanced once per frame, never 0 or 2 times).
    #[test]
    fn triggered_physics_advances_exactly_one_period_per_frame() {
        use nhwmm_boards::link::{Link, LinkConfig};
        use nhwmm_boards::transport::Endpoint;
        let emu = Emulator::start(EmulatorConfig::default(), Some("127.0.0.1:0"), false).unwrap();
        let addr = emu.tcp_addr.unwrap().to_string();
        let (mut link, hello) = Link::open(LinkConfig {
            endpoint: Endpoint::Tcp(addr),
            timeout: Duration::from_secs(5),
            pwm_bits: 11,
            frame_log: None,
            spin: Duration::ZERO,
        })
        .unwrap();
        let frames = 10_000u32;
        let mut ticks = Vec::with_capacity(frames as usize);
        for k in 0..frames {
            let d = i16::try_from(k % 200).unwrap() - 100;
            ticks.push(link.exchange([d, -d, d / 2, 0]).unwrap().tick);
        }
        assert_eq!(
            ticks[0], hello.tick,
            "the first report samples before any tick"
        );
        for (k, w) in ticks.windows(2).enumerate() {
            assert_eq!(w[1].wrapping_sub(w[0]), 1, "frames {k} and {}", k + 1);
        }
        // the last command's tick has run too, once its report went out
        let deadline = Instant::now() + Duration::from_secs(5);
        while emu.board().snapshot().tick != hello.tick + frames && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(emu.board().snapshot().tick, hello.tick + frames);
        let stats = emu.board().clock_stats();
        assert_eq!(stats.commands, u64::from(frames));
        assert_eq!(
            stats.ticks_between_commands,
            [0, u64::from(frames) - 1, 0, 0]
        );
        assert_eq!(stats.drift_ticks(), 0);
        assert_eq!(link.stats.frame_errors, 0);
    }

    /// Each session starts like the first: a second connection's handshake and
    /// reports see the robot at its initial state again, not where the first left it.
    #[test]
    fn a_second_session_starts_like_the_first() {
        use nhwmm_boards::link::{Link, LinkConfig};
        use nhwmm_boards::transport::Endpoint;
        let emu = Emulator::start(EmulatorConfig::default(), Some("127.0.0.1:0"), false).unwrap();
        let addr = emu.tcp_addr.unwrap().to_string();
        let session = || {
            let (mut link, hello) = Link::open(LinkConfig {
                endpoint: Endpoint::Tcp(addr.clone()),
                timeout: Duration::from_secs(5),
                pwm_bits: 11,
                frame_log: None,
                spin: Duration::ZERO,
            })
            .unwrap();
            let reports: Vec<_> = (0..300)
                .map(|_| link.exchange([400, -300, 200, 100]).unwrap())
                .map(|r| (r.tick, r.counts))
                .collect();
            (hello.tick, hello.counts, reports)
        };
        let first = session();
        // the robot moved in the first session
        assert_ne!(first.2[0].1, first.2[299].1);
        let second = session();
        assert_eq!(second, first);
    }

    /// A resent command (same sequence number) is answered with the same report
    /// and moves the physics no further.
    #[test]
    fn a_resent_command_is_answered_again_without_a_second_tick() {
        use nhwmm_boards::protocol::{encode, Deframer, Frame, Message, PROTOCOL_VERSION};
        use std::io::{Read, Write};
        let emu = Emulator::start(EmulatorConfig::default(), Some("127.0.0.1:0"), false).unwrap();
        let mut tcp = std::net::TcpStream::connect(emu.tcp_addr.unwrap()).unwrap();
        tcp.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut deframer = Deframer::new();
        let mut next = |tcp: &mut std::net::TcpStream| -> Frame {
            let mut b = [0u8; 1];
            loop {
                tcp.read_exact(&mut b).unwrap();
                if let Some(f) = deframer.push(b[0]) {
                    return f.unwrap();
                }
            }
        };
        let hello = Message::Hello {
            nonce: 7,
            version: PROTOCOL_VERSION,
            channels: JOINTS as u8,
        };
        tcp.write_all(&encode(&Frame { seq: 1, msg: hello }))
            .unwrap();
        assert!(matches!(next(&mut tcp).msg, Message::HelloAck { .. }));
        let pwm = encode(&Frame {
            seq: 2,
            msg: Message::Pwm {
                duties: [300, 300, 0, 0],
            },
        });
        tcp.write_all(&pwm).unwrap();
        let first = next(&mut tcp).msg;
        tcp.write_all(&pwm).unwrap();
        let again = next(&mut tcp).msg;
        assert_eq!(first, again);
        let Message::Report { tick, .. } = first else {
            panic!("{first:?}")
        };
        let deadline = Instant::now() + Duration::from_secs(5);
        while emu.board().snapshot().tick == tick && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        std::thread::sleep(Duration::from_millis(20));
        assert_eq!(emu.board().snapshot().tick, tick + 1);
        assert_eq!(emu.board().clock_stats().commands, 1);
    }

    /// The case-2 pulse acts on the ticks whose start time (from the first command)
    /// lies in it, by the rule the plant uses.
    #[test]
    fn the_pulse_pushes_over_its_ticks_only() {
        let pulse = Pulse {
            f_x: -30.0,
            f_y: 20.0,
            t: 0.005,
            duration: 0.003,
        };
        let run = |pulse: Option<Pulse>| {
            let board = Board::new(EmulatorConfig {
                pulse,
                ..Default::default()
            });
            let mut states = vec![];
            for _ in 0..12 {
                board.command([0; JOINTS]);
                board.trigger();
                states.push(board.snapshot().robot);
            }
            states
        };
        let (pushed, free) = (run(Some(pulse)), run(None));
        // ticks 0..4 start before the pulse: identical; tick 5 starts at 5 ms
        assert_eq!(pushed[..5], free[..5]);
        assert_ne!(pushed[5], free[5]);
    }

    /// Free-running: the physics ticks on its own clock, and the statistics say
    /// how the commands fell between its ticks.
    #[test]
    fn free_running_physics_ticks_by_itself_and_its_drift_is_counted() {
        let board = Arc::new(Board::new(EmulatorConfig {
            clock: Clock::FreeRunning,
            ..Default::default()
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let (b, st) = (board.clone(), stop.clone());
        let physics = std::thread::spawn(move || physics_loop(&b, &st));
        let t0 = board.command([0; JOINTS]).tick;
        let deadline = Instant::now() + Duration::from_secs(10);
        while board.snapshot().tick < t0 + 5 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(1));
        }
        let t1 = board.command([0; JOINTS]).tick;
        stop.store(true, Ordering::Relaxed);
        physics.join().unwrap();
        assert!(t1 >= t0 + 5, "{t0} -> {t1}");
        let stats = board.clock_stats();
        assert_eq!(stats.commands, 2);
        assert_eq!(stats.ticks, u64::from(t1 - t0));
        assert_eq!(stats.drift_ticks(), i64::from(t1 - t0) - 1);
        assert_eq!(stats.ticks_between_commands[3], 1);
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
